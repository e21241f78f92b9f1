//! Errors of the core: bad input and integration failures, never panics.

use std::fmt;

#[derive(Clone, Debug, PartialEq)]
pub enum SolveError {
    /// An input is out of its allowed range (name, value, what is allowed).
    InvalidInput(String),
    /// Too many events at (nearly) one instant: a Zeno cascade the model did not resolve.
    Zeno { t: f64, count: usize, unit: TimeUnit },
    /// The step size fell below what floating point can resolve.
    StepTooSmall { t: f64, h: f64, unit: TimeUnit },
    /// More steps than allowed.
    TooManySteps { t: f64, steps: usize, unit: TimeUnit },
    /// The right-hand side or an event function produced NaN or infinity.
    NonFinite { t: f64, unit: TimeUnit },
    /// A fixed step of size `h` turned a finite state (its slope a number) into NaN or infinity:
    /// the step exceeds the explicit method's stability limit for a fast time constant of the
    /// model (the step size is the caller's choice, so this is bad input, not a failure).
    UnstableStep { t: f64, h: f64, unit: TimeUnit },
    /// The iteration matrix of an implicit method stayed singular as the step was halved.
    SingularMatrix { t: f64, unit: TimeUnit },
}

/// The unit of the time `t` an integration failure reports: the model's own (as the solver sees
/// it: dimensionless for paper 001's gas injector, seconds for the jet injector), or converted
/// by the model with [`SolveError::in_time_unit`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeUnit {
    /// The model's time variable, whatever its unit.
    #[default]
    Model,
    Seconds,
    Milliseconds,
}

impl fmt::Display for TimeUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TimeUnit::Model => " (model time)",
            TimeUnit::Seconds => " s",
            TimeUnit::Milliseconds => " ms",
        })
    }
}

impl SolveError {
    /// The same error with its time `t` (in the model's time variable) reported as `t * scale`
    /// in `unit`; other errors unchanged.
    pub fn in_time_unit(self, scale: f64, unit: TimeUnit) -> SolveError {
        let conv = |t: f64| t * scale;
        match self {
            SolveError::Zeno { t, count, .. } => SolveError::Zeno { t: conv(t), count, unit },
            SolveError::StepTooSmall { t, h, .. } => SolveError::StepTooSmall { t: conv(t), h: conv(h), unit },
            SolveError::TooManySteps { t, steps, .. } => SolveError::TooManySteps { t: conv(t), steps, unit },
            SolveError::NonFinite { t, .. } => SolveError::NonFinite { t: conv(t), unit },
            SolveError::UnstableStep { t, h, .. } => SolveError::UnstableStep { t: conv(t), h: conv(h), unit },
            SolveError::SingularMatrix { t, .. } => SolveError::SingularMatrix { t: conv(t), unit },
            e @ SolveError::InvalidInput(_) => e,
        }
    }
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::InvalidInput(m) => write!(f, "{m}"),
            SolveError::Zeno { t, count, unit } => write!(
                f,
                "Zeno guard: {count} events within one instant at t = {t:.9e}{unit}; the cascade was not resolved"
            ),
            SolveError::StepTooSmall { t, h, unit } => write!(f, "step size {h:.3e}{unit} too small at t = {t:.9e}{unit}"),
            SolveError::TooManySteps { t, steps, unit } => {
                write!(
                    f,
                    "more than {steps} steps (the step limit of one run) before t = {t:.9e}{unit}: the parameters make \
                     the model too stiff for this integrator; check them, or loosen the tolerance"
                )
            }
            SolveError::NonFinite { t, unit } => write!(f, "the state became NaN or infinite at t = {t:.9e}{unit}"),
            SolveError::UnstableStep { t, h, unit } => write!(
                f,
                "the fixed step dt = {h:.3e}{unit} is unstable at t = {t:.9e}{unit}: a time constant of the model is \
                 shorter than the step allows (explicit Euler needs dt < 2 tau, RK4 dt < 2.78 tau); use an adaptive \
                 integrator (dopri5, rodas) or a smaller dt_ms"
            ),
            SolveError::SingularMatrix { t, unit } => {
                write!(f, "the iteration matrix I / (h gamma) - df/dy is singular at t = {t:.9e}{unit}, also after halving the step")
            }
        }
    }
}

impl std::error::Error for SolveError {}

/// A number as a message shows it: Rust's shortest round-trip text, or the exponent form
/// ("1e+300", "1e-9") when the plain text would be long. Rust prints `1e300` as 301 digits.
pub fn short(v: f64) -> String {
    let plain = format!("{v}");
    if plain.len() <= 6 || !v.is_finite() {
        return plain;
    }
    let exp = format!("{v:e}");
    let exp = match exp.split_once('e') {
        Some((mantissa, e)) if !e.starts_with('-') => format!("{mantissa}e+{e}"),
        _ => exp,
    };
    if exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// Check that `value` is finite and within [lo, hi]; the message names the input and the range.
pub fn check_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64, SolveError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(SolveError::InvalidInput(format!(
            "{name} = {} is outside the allowed range [{}, {}]",
            short(value),
            short(lo),
            short(hi)
        )))
    }
}

/// Check that `value` is finite and strictly positive.
pub fn check_positive(name: &str, value: f64) -> Result<f64, SolveError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SolveError::InvalidInput(format!("{name} = {} must be a finite number > 0", short(value))))
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(short(1e300), "1e+300");
        assert_eq!(short(-1e300), "-1e+300");
        assert_eq!(short(1e-9), "1e-9");
        assert_eq!(short(2.5e-12), "2.5e-12");
        assert_eq!(short(8.4), "8.4");
        assert_eq!(short(10000.0), "10000");
        assert_eq!(short(0.001), "0.001");
        assert_eq!(short(1e9), "1e+9");
        assert_eq!(short(9.6e-5), "9.6e-5");
        assert_eq!(short(12345678.9), "12345678.9");
        assert_eq!(short(0.30000000000000004), "0.30000000000000004");
        assert_eq!(short(f64::NAN), "NaN");
        assert_eq!(short(f64::NEG_INFINITY), "-inf");
        assert_eq!(short(f64::MAX).len(), "1.7976931348623157e+308".len());
    }
}

//! Errors of the core: bad input and integration failures, never panics.

use std::fmt;

#[derive(Clone, Debug, PartialEq)]
pub enum SolveError {
    /// An input is out of its allowed range (name, value, what is allowed).
    InvalidInput(String),
    /// Too many events at (nearly) one instant: a Zeno cascade the model did not resolve.
    Zeno { t: f64, count: usize },
    /// The step size fell below what floating point can resolve.
    StepTooSmall { t: f64, h: f64 },
    /// More steps than allowed.
    TooManySteps { t: f64, steps: usize },
    /// The right-hand side or an event function produced NaN or infinity.
    NonFinite { t: f64 },
    /// The iteration matrix of an implicit method stayed singular as the step was halved.
    SingularMatrix { t: f64 },
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::InvalidInput(m) => write!(f, "{m}"),
            SolveError::Zeno { t, count } => write!(
                f,
                "Zeno guard: {count} events within one instant at t = {t:.9e} s; the cascade was not resolved"
            ),
            SolveError::StepTooSmall { t, h } => write!(f, "step size {h:.3e} too small at t = {t:.9e}"),
            SolveError::TooManySteps { t, steps } => {
                write!(f, "more than {steps} steps before t = {t:.9e}; raise max_steps or loosen the tolerance")
            }
            SolveError::NonFinite { t } => write!(f, "the state became NaN or infinite at t = {t:.9e}"),
            SolveError::SingularMatrix { t } => {
                write!(f, "the iteration matrix I / (h gamma) - df/dy is singular at t = {t:.9e}, also after halving the step")
            }
        }
    }
}

impl std::error::Error for SolveError {}

/// Check that `value` is finite and within [lo, hi]; the message names the input and the range.
pub fn check_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64, SolveError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(SolveError::InvalidInput(format!("{name} = {value} is outside the allowed range [{lo}, {hi}]")))
    }
}

/// Check that `value` is finite and strictly positive.
pub fn check_positive(name: &str, value: f64) -> Result<f64, SolveError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SolveError::InvalidInput(format!("{name} = {value} must be a finite number > 0")))
    }
}

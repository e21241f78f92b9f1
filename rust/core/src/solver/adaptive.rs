//! What the adaptive steppers share: Hairer's error norm, his initial-step guess (HINIT), and the
//! step-size bookkeeping around each controller (clamping onto a limit, rejection, growth).

use super::Stats;
use crate::error::{SolveError, TimeUnit};
use crate::hybrid::system::{State, System};

/// sqrt(mean((v_i / sk_i)^2)), the error norm of Hairer's codes (dopri5.f, rodas.f).
#[inline]
fn rms_scaled<const N: usize>(v: &State<N>, sk: &State<N>) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        let r = v[i] / sk[i];
        s += r * r;
    }
    (s / N as f64).sqrt()
}

/// The tolerances and limits an initial-step guess needs.
pub(super) struct StepLimits {
    pub rtol: f64,
    pub atol: f64,
    pub h_max: f64,
    /// 1 / (order of the error estimate's lower-order method + 1): 1/5 for DOPRI5, 1/4 for RODAS.
    pub expo: f64,
}

/// Hairer's HINIT (dopri5.f, Hairer, Norsett & Wanner I, sec. II.4): a first step from the size
/// of f0 = f(t, y) and an estimate of the second derivative, at most `span`.
pub(super) fn initial_step<const N: usize, S: System<N>>(
    sys: &S,
    t: f64,
    y: &State<N>,
    f0: &State<N>,
    span: f64,
    lim: &StepLimits,
    stats: &mut Stats,
) -> f64 {
    let sk = y.map(|v| lim.atol + lim.rtol * v.abs());
    let dnf = rms_scaled(f0, &sk);
    let dny = rms_scaled(y, &sk);
    let mut h = if dnf <= 1e-5 || dny <= 1e-5 { 1e-6 } else { 0.01 * dny / dnf };
    h = h.min(lim.h_max).min(span);
    let y1 = y + f0 * h;
    let f1 = sys.rhs(t + h, &y1);
    stats.n_rhs += 1;
    let der2 = rms_scaled(&(f1 - f0), &sk) / h;
    let der12 = der2.abs().max(dnf);
    let h1 = if der12 <= 1e-15 { (h * 1e-3).max(1e-6) } else { (0.01 / der12).powf(lim.expo) };
    // HINIT guesses from |y| / |f|, which is meaningless for a state at zero (a body just
    // stopped on a stop): never start below 1e4 ulps of t, the controller shrinks if needed.
    let floor = 1e4 * f64::EPSILON * t.abs();
    (100.0 * h).min(h1).max(floor).min(lim.h_max).min(span)
}

/// The step to try from `t` with the proposal `h`: the proposal, or exactly what is left up to
/// `t_limit` when it would reach or pass it (then `true`: the step is clamped). A step that
/// floating point cannot resolve at `t` is an error.
#[inline]
pub(super) fn trial_step(h: f64, t: f64, t_limit: f64) -> Result<(f64, bool), SolveError> {
    let remaining = t_limit - t;
    let clamped = h >= remaining;
    let h = if clamped { remaining } else { h };
    if !(h > 16.0 * f64::EPSILON * t.abs().max(1e-300)) {
        return Err(SolveError::StepTooSmall { t, h, unit: TimeUnit::Model });
    }
    Ok((h, clamped))
}

/// The error norm of a step from `y` to `y1` with the error estimate `err_vec` (Hairer's
/// sk_i = atol + rtol max(|y_i|, |y1_i|)); infinite when the estimate or `y1` is not finite, so
/// that the step is rejected and shrunk.
#[inline]
pub(super) fn step_error<const N: usize>(err_vec: &State<N>, y: &State<N>, y1: &State<N>, rtol: f64, atol: f64) -> f64 {
    let sk = y.zip_map(y1, |a, b| atol + rtol * a.abs().max(b.abs()));
    let err = rms_scaled(err_vec, &sk);
    if err.is_finite() && y1.iter().all(|v| v.is_finite()) {
        err
    } else {
        f64::INFINITY
    }
}

/// The next proposal after an accepted step `h` whose controller asks for `h_new`: no growth
/// right after a rejection; a step shortened to land on a time event says little about the next
/// one, so it keeps the earlier proposal `h_proposed` if that is longer (a too-long try is simply
/// rejected); at most `h_max`.
#[inline]
pub(super) fn accepted_proposal(h_new: f64, h: f64, h_proposed: f64, last_rejected: bool, clamped: bool, h_max: f64) -> f64 {
    let mut h_new = h_new;
    if last_rejected {
        h_new = h_new.min(h);
    }
    if clamped {
        h_new = h_new.max(h_proposed);
    }
    h_new.min(h_max)
}

/// The next try after a rejected step `h`: `h / shrink`. A non-finite error (NaN or infinity in
/// the stages) that has shrunk the step to nothing is an error at `t`.
#[inline]
pub(super) fn rejected_proposal(h: f64, shrink: f64, err: f64, t: f64) -> Result<f64, SolveError> {
    let h = h / shrink;
    if !err.is_finite() && h < 1e-300 {
        return Err(SolveError::NonFinite { t, unit: TimeUnit::Model });
    }
    Ok(h)
}

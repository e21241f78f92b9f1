//! What the adaptive steppers share: Hairer's error norm and his initial-step guess (HINIT).

use super::Stats;
use crate::hybrid::system::{State, System};

/// sqrt(mean((v_i / sk_i)^2)), the error norm of Hairer's codes (dopri5.f, rodas.f).
#[inline]
pub(super) fn rms_scaled<const N: usize>(v: &State<N>, sk: &State<N>) -> f64 {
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

//! The homogeneous part of the needle law in free flight, X'' + 2 zeta X' + k X = 0 (paper 001,
//! eq. 10 with the forcing moved to the particular solution; module docs of [`super`]): its
//! basis p = e^(-zeta t) C(t), q = e^(-zeta t) S(t) in the three damping cases, the reach of a
//! flight's Taylor series, and the zeros of a homogeneous solution alpha p + beta q in closed
//! form.

use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Damping {
    /// lambda < 0: w = sqrt(-lambda)
    Under { omega: f64 },
    /// lambda = 0
    Critical,
    /// lambda > 0: mu = sqrt(lambda); the exponents -zeta + mu (computed as -k / (zeta + mu))
    /// and -zeta - mu
    Over { mu: f64, slow: f64, fast: f64 },
}

/// The homogeneous part of X'' + 2 zeta X' + k X = C (k > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator {
    pub(super) zeta: f64,
    pub(super) k: f64,
    pub(super) damping: Damping,
    /// The largest |root| R of r^2 + 2 zeta r + k.
    reach: f64,
    /// Where a flight's Taylor series holds: SERIES_REACH / R.
    pub(super) t_series: f64,
}

/// A homogeneous solution alpha p + beta q in the basis of an [`Oscillator`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Hom {
    pub alpha: f64,
    pub beta: f64,
}

impl Oscillator {
    pub fn new(zeta: f64, k: f64) -> Self {
        let lambda = zeta * zeta - k;
        let damping = if lambda < 0.0 {
            Damping::Under { omega: (-lambda).sqrt() }
        } else if lambda == 0.0 {
            Damping::Critical
        } else {
            let mu = lambda.sqrt();
            Damping::Over { mu, slow: -k / (zeta + mu), fast: -zeta - mu }
        };
        let reach = match damping {
            Damping::Under { .. } | Damping::Critical => k.sqrt(),
            Damping::Over { fast, .. } => -fast,
        };
        Oscillator { zeta, k, damping, reach, t_series: SERIES_REACH / reach }
    }

    /// The largest |root| of r^2 + 2 zeta r + k (the fastest rate of a flight).
    pub(super) fn reach(&self) -> f64 {
        self.reach
    }


    /// (p, q) = e^(-zeta t) (C(t), S(t)) (module docs).
    #[inline]
    pub(super) fn basis(&self, t: f64) -> (f64, f64) {
        match self.damping {
            Damping::Under { omega } => {
                let e = (-self.zeta * t).exp();
                let (s, c) = (omega * t).sin_cos();
                (e * c, e * s / omega)
            }
            Damping::Critical => {
                let e = (-self.zeta * t).exp();
                (e, e * t)
            }
            Damping::Over { mu, slow, fast } => {
                if mu * t < 1.0 {
                    let e = (-self.zeta * t).exp();
                    (e * (mu * t).cosh(), e * (mu * t).sinh() / mu)
                } else {
                    // e^(-zeta t) cosh / sinh(mu t) as two exponentials (no overflow).
                    let (a, b) = ((slow * t).exp(), (fast * t).exp());
                    (0.5 * (a + b), 0.5 * (a - b) / mu)
                }
            }
        }
    }

    /// (D + r) h in the basis, D = d/dt: from p' = (zeta^2 - k) q - zeta p and q' = p - zeta q,
    /// (D + r)(alpha p + beta q) = ((r - zeta) alpha + beta) p + ((zeta^2 - k) alpha + (r - zeta) beta) q.
    #[inline]
    pub(super) fn apply(&self, r: f64, h: Hom) -> Hom {
        let (z, lam) = (self.zeta, self.zeta * self.zeta - self.k);
        Hom { alpha: (r - z) * h.alpha + h.beta, beta: lam * h.alpha + (r - z) * h.beta }
    }

    /// The first zero of alpha p + beta q strictly after `t_from` >= 0 (None: there is none).
    ///
    /// alpha p + beta q = e^(-zeta t) (alpha C(t) + beta S(t)), so: tan(wt) = -alpha w / beta,
    /// zeros pi / w apart (under); t = -alpha / beta (critical); tanh(mu t) = -alpha mu / beta,
    /// at most one (over).
    pub(super) fn zero_after(&self, h: Hom, t_from: f64) -> Option<f64> {
        let (a, b) = (h.alpha, h.beta);
        if a == 0.0 && b == 0.0 {
            return None;
        }
        match self.damping {
            Damping::Under { omega } => {
                let mut theta = if b == 0.0 { 0.5 * PI } else { (-a * omega / b).atan() };
                if theta <= 0.0 {
                    theta += PI;
                }
                let n = ((omega * t_from - theta) / PI).ceil().max(0.0);
                let mut t = (theta + n * PI) / omega;
                if t <= t_from {
                    t = (theta + (n + 1.0) * PI) / omega;
                }
                Some(t)
            }
            Damping::Critical => {
                let t = -a / b;
                (t > t_from && t.is_finite()).then_some(t)
            }
            Damping::Over { mu, .. } => {
                let r = -a * mu / b;
                let t = if r > 0.0 && r < 1.0 { r.atanh() / mu } else { return None };
                (t > t_from).then_some(t)
            }
        }
    }
}

/// Terms of the Taylor series of a flight (degree 14).
pub(super) const SERIES_TERMS: usize = 15;
/// The series is used for R t <= this, R = the largest |root| of r^2 + 2 zeta r + k: the
/// coefficients grow like R^n / n!, so the first term left out is below 0.3^15 / 15! = 1e-20 of
/// the flight's scale (|Y0| + |V0| / R).
pub(super) const SERIES_REACH: f64 = 0.3;

/// 1 / n! for the series.
pub(super) const INV_FACTORIAL: [f64; SERIES_TERMS] = {
    let mut t = [1.0; SERIES_TERMS];
    let mut n = 1;
    while n < SERIES_TERMS {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

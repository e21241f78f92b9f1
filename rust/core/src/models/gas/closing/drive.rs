//! The coil after the pulse in closed form (docs/effects.md: `eddy_current_lag`,
//! `current_decay`): from the state at the start of a segment (a flight, a rest), the coil's
//! force on the needle as a sum of decaying exponentials of the local time tau, the current, the
//! lagged force, and the time of the branch switch.
//!
//! The static force is eq. 11 of paper 001 on the current magnetization branch,
//! F_static(I) = (g1 + g2 I)^2 (docs/models/gas.md, "Equations"). After the pulse:
//! - `current_decay` (tau_off dI/dt = -I): I = I_s e^(-r_o tau), r_o = 1 / tau_off, so
//!   F_static = g1^2 + 2 g1 g2 I_s e^(-r_o tau) + g2^2 I_s^2 e^(-2 r_o tau); without it I = 0;
//! - `eddy_current_lag` (tau_e dF/dt = F_static(I) - F): the force on the needle is the lagged F,
//!   the static force filtered at r_e = 1 / tau_e. Each term b e^(-r tau) of F_static gives
//!   b r_e / (r_e - r) e^(-r tau) in F, and F(0) = F_s sets the amplitude of e^(-r_e tau);
//!   without `current_decay`, F = g1^2 + (F_s - g1^2) e^(-r_e tau).
//!
//! A rate of the current equal to the lag's (tau_off = tau_e or 2 tau_e) makes those amplitudes
//! large, and they cancel (the exact solution has a t e^(-r tau) term there): within
//! [`LAG_RESONANCE_GAP`] of it the closing phase is integrated numerically.
//!
//! The branch switch from "+" to "-" (I falls through I_g, Fig. 7) is at
//! tau_b = ln(I_s / I_g) / r_o: a segment ends there, and the model's own event applies it.

use super::super::model::{idx, ClosingDrive, Magnetization};
use super::expsum::{ExpSum, MAX_RATES};
use super::forced::{resonates, Forcing};
use super::oscillator::Oscillator;
use crate::hybrid::system::State;

/// The smallest |r_e - r| / r_e of a current rate r and the lag rate r_e handled in closed form
/// (module docs): the amplitudes stay below 100 times those of the static force.
pub(super) const LAG_RESONANCE_GAP: f64 = 1e-2;

/// A forcing term whose whole effect on the lift from here on is below this (X units) is left
/// out of the needle's forcing: the response of X'' + 2 zeta X' + k X = a e^(-r t) from rest is
/// bounded by |a| / r^2 (|q(t)| <= t e^(-(zeta - mu) t)), its velocity by |a| / r.
pub(super) const NEGLIGIBLE_LIFT: f64 = 1e-17;

/// Rates above this (time constants below ~1.5e-6 ms) are not taken in closed form (their
/// powers in the Taylor series would overflow long before they matter).
const MAX_RATE: f64 = 1e6;

/// The coil from the start of one segment of the closing phase (module docs).
#[derive(Clone, Copy, Debug)]
pub(super) struct Coil {
    /// The force on the needle: f_inf + sum_j a_j e^(-r_j tau) (every term, for the state).
    f_inf: f64,
    n: usize,
    a: [f64; MAX_RATES],
    r: [f64; MAX_RATES],
    /// Which terms the needle's forcing keeps (the others are negligible, [`NEGLIGIBLE_LIFT`]).
    kept: [bool; MAX_RATES],
    /// The current at the start and its decay rate (0 without `current_decay`).
    i_s: f64,
    r_o: f64,
    /// The force is the lagged state F (`eddy_current_lag`).
    lagged: bool,
    /// F_static(I(tau)) - F(tau) with the lag: the force-peak function.
    peak: Option<ExpSum>,
    /// Local time of the branch switch "+" -> "-" (None: none to come).
    t_branch: Option<f64>,
    /// c_gas = -g3 P + g5.
    c_gas: f64,
    f_release: f64,
}

impl Coil {
    /// The coil from the state `y` on `branch`; None where the closed form does not apply (a rate
    /// at the lag's, or one too fast, module docs).
    pub fn new(drive: &ClosingDrive, branch: Magnetization, y: &State<6>) -> Option<Self> {
        let (g1, g2) = drive.branch[branch as usize];
        let (i_s, r_o) = match drive.decay_rate {
            Some(r) => (y[idx::CURRENT], r),
            None => (0.0, 0.0),
        };
        // F_static(I(tau)) = g1^2 + b1 e^(-r_o tau) + b2 e^(-2 r_o tau) (terms b != 0).
        let stat_all = [(2.0 * g1 * g2 * i_s, r_o), (g2 * g2 * i_s * i_s, 2.0 * r_o)];
        let n_stat = if r_o > 0.0 { 2 } else { 0 };
        let stat = stat_all[..n_stat].iter().filter(|(b, _)| *b != 0.0);
        let f_inf = g1 * g1;
        let mut coil = Coil {
            f_inf,
            n: 0,
            a: [0.0; MAX_RATES],
            r: [0.0; MAX_RATES],
            kept: [false; MAX_RATES],
            i_s,
            r_o,
            lagged: drive.lag_rate.is_some(),
            peak: None,
            t_branch: None,
            c_gas: drive.c_gas,
            f_release: drive.f_release,
        };
        match drive.lag_rate {
            None => {
                for &(b, r) in stat {
                    coil.push(b, r);
                }
            }
            Some(r_e) => {
                let f0 = y[idx::LAGGED_FORCE];
                let mut peak = ExpSum::default();
                let mut rest = f0 - f_inf;
                for &(b, r) in stat {
                    if !((r_e - r).abs() >= LAG_RESONANCE_GAP * r_e) {
                        return None;
                    }
                    let a = b * r_e / (r_e - r);
                    coil.push(a, r);
                    peak.push(b - a, r);
                    rest -= a;
                }
                if rest != 0.0 {
                    coil.push(rest, r_e);
                    peak.push(-rest, r_e);
                }
                coil.peak = Some(peak);
            }
        }
        if coil.r[..coil.n].iter().any(|&r| !(r <= MAX_RATE)) {
            return None;
        }
        for j in 0..coil.n {
            let r = coil.r[j];
            coil.kept[j] = coil.a[j].abs() * (1.0 / r).max(1.0 / (r * r)) > NEGLIGIBLE_LIFT;
        }
        if r_o > 0.0 && branch == Magnetization::Plus && i_s > 0.0 {
            let t = (i_s / drive.i_g).ln() / r_o;
            coil.t_branch = (t >= 0.0).then_some(t);
        }
        Some(coil)
    }

    fn push(&mut self, a: f64, r: f64) {
        self.a[self.n] = a;
        self.r[self.n] = r;
        self.n += 1;
    }

    /// Does a rate of the force meet a decay rate of the needle (`forced::resonates`)? The
    /// closing phase is then integrated (module docs of [`super`]).
    pub fn resonates(&self, osc: &Oscillator) -> bool {
        (0..self.n).any(|j| self.kept[j] && resonates(osc, self.r[j]))
    }

    /// Is the force constant from here on (every term negligible, no branch switch to come)?
    pub fn is_constant(&self) -> bool {
        self.t_branch.is_none() && !self.kept[..self.n].iter().any(|&k| k)
    }

    /// The force's limit (the constant term): g1^2 of the branch.
    pub fn f_inf(&self) -> f64 {
        self.f_inf
    }

    /// The local time of the branch switch, if one is to come.
    pub fn t_branch(&self) -> Option<f64> {
        self.t_branch
    }

    /// The force on the needle the needle's law keeps, as an [`ExpSum`] of tau.
    pub fn force(&self) -> ExpSum {
        let mut g = ExpSum::default();
        g.push(self.f_inf, 0.0);
        for j in 0..self.n {
            if self.kept[j] {
                g.push(self.a[j], self.r[j]);
            }
        }
        g
    }

    /// The needle's forcing in free flight in direction s: F_em(tau) + c_gas - g4 s (eq. 10 with
    /// the spring and damping on the left-hand side).
    pub fn forcing(&self, g4_s: f64) -> Forcing {
        let mut f = Forcing { c: self.f_inf + self.c_gas - g4_s, ..Forcing::default() };
        for j in 0..self.n {
            if self.kept[j] {
                f.a[f.n] = self.a[j];
                f.r[f.n] = self.r[j];
                f.n += 1;
            }
        }
        f
    }

    /// The applied force at rest at lift `x` (eq. 10 without friction, X' = 0), k the stiffness.
    pub fn applied_at_rest(&self, x: f64, k: f64) -> ExpSum {
        self.force().plus(self.c_gas - k * x)
    }

    /// The release margin on the seat (closed-seat hold, eq. 17; `GasInjector::forces`):
    /// min(F_em - F_em(I0), F_net - g4) = F_em - max(F_em(I0), g4 - c_gas).
    pub fn seat_margin(&self, g4: f64) -> ExpSum {
        self.force().plus(-self.f_release.max(g4 - self.c_gas))
    }

    /// F_static(I) - F with the lag (the force peak is its fall through 0).
    pub fn peak(&self) -> Option<ExpSum> {
        self.peak
    }

    /// Set the coil's states of `y` (current, lagged force) at local time tau.
    #[inline]
    pub fn advance(&self, tau: f64, y: &mut State<6>) {
        if self.r_o > 0.0 {
            y[idx::CURRENT] = self.i_s * (-self.r_o * tau).exp();
        }
        if self.lagged {
            let mut f = self.f_inf;
            for j in 0..self.n {
                f += self.a[j] * (-self.r[j] * tau).exp();
            }
            y[idx::LAGGED_FORCE] = f;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(lag: Option<f64>, decay: Option<f64>) -> ClosingDrive {
        ClosingDrive {
            lag_rate: lag,
            decay_rate: decay,
            branch: [(0.3, 10.5), (3.34, 2.48)],
            i_g: 0.415,
            c_gas: -12.075,
            f_release: 19.7,
        }
    }

    /// The coil's closed form against RK4 on tau dF/dt = F_static(I) - F, tau_off dI/dt = -I.
    #[test]
    fn the_lagged_force_of_a_decaying_current() {
        let (r_e, r_o) = (9.7, 6.5);
        let d = drive(Some(r_e), Some(r_o));
        let mut y = State::<6>::zeros();
        y[idx::CURRENT] = 0.97;
        y[idx::LAGGED_FORCE] = 25.0;
        for branch in [Magnetization::Plus, Magnetization::Minus] {
            let coil = Coil::new(&d, branch, &y).unwrap();
            let (g1, g2) = d.branch[branch as usize];
            let rhs = |s: [f64; 2]| [-r_o * s[0], r_e * ((g1 + g2 * s[0]).powi(2) - s[1])];
            let (mut s, h) = ([0.97, 25.0], 1e-5);
            let n = 50_000;
            for _ in 0..n {
                let k1 = rhs(s);
                let k2 = rhs([s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]]);
                let k3 = rhs([s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]]);
                let k4 = rhs([s[0] + h * k3[0], s[1] + h * k3[1]]);
                for c in 0..2 {
                    s[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
                }
            }
            let tau = n as f64 * h;
            let mut z = y;
            coil.advance(tau, &mut z);
            assert!((z[idx::CURRENT] - s[0]).abs() < 1e-13, "{branch:?}: I {} vs {}", z[idx::CURRENT], s[0]);
            assert!((z[idx::LAGGED_FORCE] - s[1]).abs() < 1e-11, "{branch:?}: F {} vs {}", z[idx::LAGGED_FORCE], s[1]);
            // The force the needle sees is the lagged one, and the peak function is
            // F_static(I) - F.
            let f = coil.force();
            let at = |g: &ExpSum, t: f64| (0..g.n).map(|j| g.c[j] * (-g.r[j] * t).exp()).sum::<f64>();
            assert!((at(&f, tau) - s[1]).abs() < 1e-11);
            let peak = coil.peak().unwrap();
            assert!((at(&peak, tau) - ((g1 + g2 * s[0]).powi(2) - s[1])).abs() < 1e-11);
            // The switch to "-" where I = I_g, only on "+".
            match coil.t_branch() {
                Some(t) => {
                    assert_eq!(branch, Magnetization::Plus);
                    assert!((0.97 * (-r_o * t).exp() - 0.415).abs() < 1e-15);
                }
                None => assert_eq!(branch, Magnetization::Minus),
            }
        }
        // tau_off = tau_e: the closed form's amplitudes diverge; refused.
        assert!(Coil::new(&drive(Some(6.5), Some(6.5)), Magnetization::Plus, &y).is_none());
        // Without the lag the force is F_static(I) itself.
        let coil = Coil::new(&drive(None, Some(r_o)), Magnetization::Plus, &y).unwrap();
        let f = coil.force();
        let v = (0..f.n).map(|j| f.c[j] * (-f.r[j] * 0.1).exp()).sum::<f64>();
        assert!((v - (3.34 + 2.48 * 0.97 * (-r_o * 0.1f64).exp()).powi(2)).abs() < 1e-12);
    }
}

//! Dormand-Prince 5(4), after Hairer's dopri5.f (Hairer, Norsett & Wanner, "Solving Ordinary
//! Differential Equations I", sec. II.4-II.6): the same Butcher tableau, error estimate, PI step
//! control (SAFE = 0.9, FAC1 = 0.2, FAC2 = 10, BETA = 0.04), initial-step selection (HINIT) and
//! Shampine's fourth-order dense output (CONTD5), with FSAL reuse between accepted steps.

use super::adaptive::{accepted_proposal, initial_step, rejected_proposal, step_error, trial_step, StepLimits};
use super::{Stats, Stepper};
use crate::error::SolveError;
use crate::hybrid::system::{State, System};

// Butcher tableau (dopri5.f, subroutine CDOPRI).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Shampine), dopri5.f D1..D7.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step control (dopri5.f defaults).
const SAFE: f64 = 0.9;
const FAC1: f64 = 0.2; // smallest ratio h_new / h
const FAC2: f64 = 10.0; // largest ratio h_new / h
const BETA: f64 = 0.04; // PI (Lund) stabilisation
const EXPO1: f64 = 0.2 - BETA * 0.75;

/// DOPRI5 state between steps.
pub struct Dopri5<const N: usize> {
    rtol: f64,
    atol: f64,
    h_max: f64,
    /// Proposed size of the next step.
    h: f64,
    /// Error of the last accepted step (PI controller memory).
    facold: f64,
    /// The last attempt was rejected: do not grow the step right after it.
    last_rejected: bool,
    /// f(t, y) at the current point (FSAL: the last stage of the previous step).
    f0: State<N>,
    // Dense-output coefficients of the last accepted step on [t_old, t_old + h_old].
    t_old: f64,
    h_old: f64,
    rcont: [State<N>; 5],
    stats: Stats,
}

impl<const N: usize> Dopri5<N> {
    pub fn new(rtol: f64, atol: f64, h_max: f64) -> Self {
        Dopri5 {
            rtol,
            atol,
            h_max,
            h: 0.0,
            facold: 1e-4,
            last_rejected: false,
            f0: State::<N>::zeros(),
            t_old: 0.0,
            h_old: 0.0,
            rcont: [State::<N>::zeros(); 5],
            stats: Stats::default(),
        }
    }

    fn limits(&self) -> StepLimits {
        StepLimits { rtol: self.rtol, atol: self.atol, h_max: self.h_max, expo: 0.2 }
    }
}

impl<const N: usize> Stepper<N> for Dopri5<N> {
    fn restart<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, span: f64) {
        // After a discontinuity the last stage is stale (Hairer's IRTRN = 2): evaluate afresh and
        // choose a new initial step rather than reusing the pre-event one.
        self.f0 = sys.rhs(t, y);
        self.stats.n_rhs += 1;
        self.facold = 1e-4;
        self.last_rejected = false;
        self.h = initial_step(sys, t, y, &self.f0, span.max(f64::MIN_POSITIVE), &self.limits(), &mut self.stats);
    }

    fn step<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, t_limit: f64) -> Result<(f64, State<N>), SolveError> {
        loop {
            let (h, clamped) = trial_step(self.h, t, t_limit)?;
            let k1 = self.f0;
            let k2 = sys.rhs(t + C2 * h, &(y + k1 * (A21 * h)));
            let k3 = sys.rhs(t + C3 * h, &(y + (k1 * A31 + k2 * A32) * h));
            let k4 = sys.rhs(t + C4 * h, &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h));
            let k5 = sys.rhs(t + C5 * h, &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h));
            let y6 = y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h;
            let k6 = sys.rhs(t + h, &y6);
            let y1 = y + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
            // Land exactly on the limit (a time event or t_end) when the step was clamped.
            let t1 = if clamped { t_limit } else { t + h };
            let k7 = sys.rhs(t1, &y1);
            self.stats.n_rhs += 6;
            self.stats.n_steps += 1;

            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let err = step_error(&err_vec, y, &y1, self.rtol, self.atol);

            // PI step-size control (dopri5.f, labels 76-77).
            let fac11 = err.powf(EXPO1);
            if err <= 1.0 {
                let fac = (fac11 / self.facold.powf(BETA) / SAFE).clamp(1.0 / FAC2, 1.0 / FAC1);
                self.h = accepted_proposal(h / fac, h, self.h, self.last_rejected, clamped, self.h_max);
                self.facold = err.max(1e-4);
                self.last_rejected = false;
                self.stats.n_accepted += 1;

                // Dense output coefficients (CONTD5).
                let ydiff = y1 - y;
                let bspl = k1 * h - ydiff;
                self.rcont = [
                    *y,
                    ydiff,
                    bspl,
                    ydiff - k7 * h - bspl,
                    (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h,
                ];
                self.t_old = t;
                self.h_old = t1 - t;
                self.f0 = k7;
                return Ok((t1, y1));
            }
            self.stats.n_rejected += 1;
            self.last_rejected = true;
            let shrink = if err.is_finite() { (fac11 / SAFE).min(1.0 / FAC1) } else { 1.0 / FAC1 };
            self.h = rejected_proposal(h, shrink, err, t)?;
        }
    }

    fn dense(&self, t: f64) -> State<N> {
        let s = (t - self.t_old) / self.h_old;
        let s1 = 1.0 - s;
        let r = &self.rcont;
        r[0] + (r[1] + (r[2] + (r[3] + r[4] * s1) * s) * s1) * s
    }

    fn derivative(&self) -> &State<N> {
        &self.f0
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

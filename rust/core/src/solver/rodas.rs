//! RODAS, the L-stable, stiffly accurate Rosenbrock method of order 4 with an embedded order-3
//! error estimate and a dense output of order 3, after E. Hairer's rodas.f (version of October 28,
//! 1996). The method is the one of E. Hairer and G. Wanner, "Solving Ordinary Differential
//! Equations II. Stiff and Differential-Algebraic Problems", 2nd ed., Springer 1996 (HW II),
//! secs. IV.7 and VI.3 (as the code's header says), with the coefficient set METH = 1, "see book,
//! page 452" (the code's own comment). Everything here follows the code: the transformed stage
//! equations of ROSCOR (HW II sec. IV.7: unknowns u_i = sum_j gamma_ij k_j, so that no
//! matrix-vector product is needed), the coefficients of ROCOE, the dense output of CONTRO, finite
//! differences for the Jacobian and for df/dt (IJAC = 0, IDFX = 0), the error norm, and the step
//! control with Gustafsson's predictive controller (IWORK(3) = 1, the default; HW II sec. IV.8).
//!
//! One step from (t, y) with step h, E = I / (h gamma) - J, J = df/dy (t, y), f_t = df/dt (t, y):
//!
//! ```text
//! E u_i = f(t + c_i h, y + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j + h d_i f_t,  i = 1..6
//! y_emb = y + sum_{j<=4} a_5j u_j + u_5          (order 3; stage 6 is evaluated there)
//! y1    = y_emb + u_6                            (order 4); the error estimate is u_6
//! ```
//!
//! Stiff accuracy (the solution is the last stage's point) makes the method L-stable and free of
//! the order reduction of non-stiffly-accurate methods on very stiff components (HW II sec. IV.15).
//! The Jacobian is recomputed at the start of every step and kept across rejected attempts
//! (rodas.f does the same): the method is only of order 4 with the exact Jacobian (it is not a
//! W-method), and keeping it across accepted steps costs more rejections than it saves
//! (docs/numerics.md gives the measurement).

// The coefficients keep rodas.f's 16 printed digits, a few beyond what f64 holds.
#![allow(clippy::excessive_precision)]

use super::adaptive::{accepted_proposal, initial_step, rejected_proposal, step_error, trial_step, StepLimits};
use super::{Stats, Stepper};
use crate::error::{SolveError, TimeUnit};
use crate::hybrid::system::{State, System};
use nalgebra::SMatrix;

// Coefficients of rodas.f, subroutine ROCOE, METH = 1 (16 digits as printed there).
const GAMMA: f64 = 0.25;
// Stage times c_i (C2, C3, C4; stages 5 and 6 are at t + h).
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
// Weights d_i of h df/dt in stages 1-4 (ROCOE's D1..D4; zero for stages 5 and 6).
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.3620000000000023e-01;
// a_ij (ROCOE A21..A54).
const A21: f64 = 0.1544000000000000e+01;
const A31: f64 = 0.9466785280815826e+00;
const A32: f64 = 0.2557011698983284e+00;
const A41: f64 = 0.3314825187068521e+01;
const A42: f64 = 0.2896124015972201e+01;
const A43: f64 = 0.9986419139977817e+00;
const A51: f64 = 0.1221224509226641e+01;
const A52: f64 = 0.6019134481288629e+01;
const A53: f64 = 0.1253708332932087e+02;
const A54: f64 = -0.6878860361058950e+00;
// c_ij (ROCOE C21..C65).
const C21: f64 = -0.5668800000000000e+01;
const C31: f64 = -0.2430093356833875e+01;
const C32: f64 = -0.2063599157091915e+00;
const C41: f64 = -0.1073529058151375e+00;
const C42: f64 = -0.9594562251023355e+01;
const C43: f64 = -0.2047028614809616e+02;
const C51: f64 = 0.7496443313967647e+01;
const C52: f64 = -0.1024680431464352e+02;
const C53: f64 = -0.3399990352819905e+02;
const C54: f64 = 0.1170890893206160e+02;
const C61: f64 = 0.8083246795921522e+01;
const C62: f64 = -0.7981132988064893e+01;
const C63: f64 = -0.3152159432874371e+02;
const C64: f64 = 0.1631930543123136e+02;
const C65: f64 = -0.6058818238834054e+01;
// Dense output (ROCOE D21..D35, used by ROSCOR's CONT and the function CONTRO).
const D21: f64 = 0.1012623508344586e+02;
const D22: f64 = -0.7487995877610167e+01;
const D23: f64 = -0.3480091861555747e+02;
const D24: f64 = -0.7992771707568823e+01;
const D25: f64 = 0.1025137723295662e+01;
const D31: f64 = -0.6762803392801253e+00;
const D32: f64 = 0.6087714651680015e+01;
const D33: f64 = 0.1643084320892478e+02;
const D34: f64 = 0.2476722511418386e+02;
const D35: f64 = -0.6594389125716872e+01;

// Step control (rodas.f defaults): 0.2 <= h_new / h <= 6 (WORK(3), WORK(4)), safety 0.9 (WORK(5)).
const SAFE: f64 = 0.9;
const FAC1: f64 = 5.0; // largest ratio h / h_new
const FAC2: f64 = 1.0 / 6.0; // smallest ratio h / h_new
/// The rounding unit of the finite differences (rodas.f's UROUND, WORK(1) default).
const UROUND: f64 = 1e-16;
/// rodas.f gives up after this many singular matrices in a row (halving h after each).
const MAX_SINGULAR: usize = 5;

/// RODAS state between steps.
pub struct Rodas<const N: usize> {
    rtol: f64,
    atol: f64,
    h_max: f64,
    /// Proposed size of the next step.
    h: f64,
    /// The last attempt was rejected: do not grow the step right after it.
    last_rejected: bool,
    /// Gustafsson's controller memory: the last accepted step and max(its error, 1e-2); `None`
    /// after a restart (rodas.f: NACCPT = 1).
    accepted: Option<(f64, f64)>,
    /// f(t, y) at the current point (the end of the last accepted step, or the restart point).
    f0: State<N>,
    /// df/dy and df/dt at the current point, once computed for it (`jac_ready`).
    jac: SMatrix<f64, N, N>,
    f_t: State<N>,
    jac_ready: bool,
    /// LU factors of E = I / (h gamma) - J and the step h they were made for.
    lu: Option<(f64, Factors<N>)>,
    // Dense output of the last accepted step on [t_old, t_old + h_old] (CONTRO's CONT).
    t_old: f64,
    h_old: f64,
    cont: [State<N>; 4],
    stats: Stats,
}

impl<const N: usize> Rodas<N> {
    pub fn new(rtol: f64, atol: f64, h_max: f64) -> Self {
        Rodas {
            rtol,
            atol,
            h_max,
            h: 0.0,
            last_rejected: false,
            accepted: None,
            f0: State::<N>::zeros(),
            jac: SMatrix::<f64, N, N>::zeros(),
            f_t: State::<N>::zeros(),
            jac_ready: false,
            lu: None,
            t_old: 0.0,
            h_old: 0.0,
            cont: [State::<N>::zeros(); 4],
            stats: Stats::default(),
        }
    }

    /// df/dy by forward differences, column j with the increment sqrt(UROUND max(1e-5, |y_j|)),
    /// and df/dt likewise with sqrt(UROUND max(1e-5, |t|)) (rodas.f, IJAC = 0 and IDFX = 0).
    fn jacobian<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>) {
        let mut yp = *y;
        for j in 0..N {
            let delt = (UROUND * y[j].abs().max(1e-5)).sqrt();
            yp[j] = y[j] + delt;
            let col = (sys.rhs(t, &yp) - self.f0) / delt;
            self.jac.set_column(j, &col);
            yp[j] = y[j];
        }
        let delt = (UROUND * t.abs().max(1e-5)).sqrt();
        self.f_t = (sys.rhs(t + delt, y) - self.f0) / delt;
        self.stats.n_rhs += N + 1;
        self.stats.n_jac += 1;
        self.jac_ready = true;
        self.lu = None;
    }

    /// Factor E = I / (h gamma) - J for step `h` unless that is already done; false when E is
    /// singular.
    fn decompose(&mut self, h: f64) -> bool {
        if matches!(self.lu, Some((hl, _)) if hl == h) {
            return true;
        }
        let e = SMatrix::<f64, N, N>::from_diagonal_element(1.0 / (h * GAMMA)) - self.jac;
        self.stats.n_lu += 1;
        self.lu = Factors::new(e).map(|f| (h, f));
        self.lu.is_some()
    }
}

/// The LU decomposition P E = L U with partial (row) pivoting of a small matrix, on the stack:
/// Gaussian elimination as in nalgebra's `LU::new`, whose own type needs a `Const<N>: DimMin`
/// bound that a generic `N` cannot show without putting it on `integrate` and every generic
/// caller; the solves are nalgebra's triangular ones.
struct Factors<const N: usize> {
    /// L below the diagonal (unit diagonal implied), U on and above it.
    lu: SMatrix<f64, N, N>,
    /// Row k was swapped with row `pivots[k]` at step k.
    pivots: [usize; N],
}

impl<const N: usize> Factors<N> {
    /// None when `a` is singular (a zero pivot, as rodas.f's DEC reports it).
    fn new(mut a: SMatrix<f64, N, N>) -> Option<Self> {
        let mut pivots = [0; N];
        for k in 0..N {
            let p = (k..N).fold(k, |p, i| if a[(i, k)].abs() > a[(p, k)].abs() { i } else { p });
            if a[(p, k)] == 0.0 {
                return None;
            }
            pivots[k] = p;
            a.swap_rows(k, p);
            let inv = 1.0 / a[(k, k)];
            for i in k + 1..N {
                a[(i, k)] *= inv;
                let l = a[(i, k)];
                for j in k + 1..N {
                    a[(i, j)] -= l * a[(k, j)];
                }
            }
        }
        Some(Factors { lu: a, pivots })
    }

    /// E^-1 b.
    #[inline]
    fn solve(&self, mut b: State<N>) -> State<N> {
        for (k, &p) in self.pivots.iter().enumerate() {
            b.swap_rows(k, p);
        }
        self.lu.solve_lower_triangular_with_diag_mut(&mut b, 1.0);
        self.lu.solve_upper_triangular_mut(&mut b);
        b
    }
}

impl<const N: usize> Stepper<N> for Rodas<N> {
    fn restart<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, span: f64) {
        // After a discontinuity: f, the Jacobian and the step are all chosen afresh.
        self.f0 = sys.rhs(t, y);
        self.stats.n_rhs += 1;
        self.jac_ready = false;
        self.lu = None;
        self.last_rejected = false;
        self.accepted = None;
        let lim = StepLimits { rtol: self.rtol, atol: self.atol, h_max: self.h_max, expo: 0.25 };
        self.h = initial_step(sys, t, y, &self.f0, span.max(f64::MIN_POSITIVE), &lim, &mut self.stats);
    }

    fn step<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, t_limit: f64) -> Result<(f64, State<N>), SolveError> {
        if !self.jac_ready {
            self.jacobian(sys, t, y);
        }
        let mut singular = 0;
        loop {
            let (h, clamped) = trial_step(self.h, t, t_limit)?;
            if !self.decompose(h) {
                // rodas.f, label 80: halve the step, give up after five singular matrices.
                singular += 1;
                if singular >= MAX_SINGULAR {
                    return Err(SolveError::SingularMatrix { t, unit: TimeUnit::Model });
                }
                self.h = 0.5 * h;
                self.last_rejected = true;
                continue;
            }
            let lu = &self.lu.as_ref().expect("factored above").1;
            // Land exactly on the limit (a time event or t_end) when the step was clamped.
            let t1 = if clamped { t_limit } else { t + h };
            let ht = self.f_t * h;
            let u1 = lu.solve(self.f0 + ht * D1);
            let f2 = sys.rhs(t + C2 * h, &(y + u1 * A21));
            let u2 = lu.solve(f2 + u1 * (C21 / h) + ht * D2);
            let f3 = sys.rhs(t + C3 * h, &(y + u1 * A31 + u2 * A32));
            let u3 = lu.solve(f3 + (u1 * C31 + u2 * C32) / h + ht * D3);
            let f4 = sys.rhs(t + C4 * h, &(y + u1 * A41 + u2 * A42 + u3 * A43));
            let u4 = lu.solve(f4 + (u1 * C41 + u2 * C42 + u3 * C43) / h + ht * D4);
            let y5 = y + u1 * A51 + u2 * A52 + u3 * A53 + u4 * A54;
            let f5 = sys.rhs(t1, &y5);
            let u5 = lu.solve(f5 + (u1 * C51 + u2 * C52 + u3 * C53 + u4 * C54) / h);
            // The embedded solution (order 3) is stage 6's point; the solution (order 4) is one
            // more solve away, and that last increment is the error estimate.
            let y_emb = y5 + u5;
            let f6 = sys.rhs(t1, &y_emb);
            let u6 = lu.solve(f6 + (u1 * C61 + u2 * C62 + u3 * C63 + u4 * C64 + u5 * C65) / h);
            let y1 = y_emb + u6;
            self.stats.n_rhs += 5;
            self.stats.n_steps += 1;

            let err = step_error(&u6, y, &y1, self.rtol, self.atol);

            // Step-size proposal (rodas.f, "COMPUTATION OF HNEW"): 0.2 <= h_new / h <= 6.
            let mut fac = (err.powf(0.25) / SAFE).clamp(FAC2, FAC1);
            if err <= 1.0 {
                // Gustafsson's predictive controller (rodas.f, PRED).
                if let Some((h_acc, err_acc)) = self.accepted {
                    let fac_gus = ((h_acc / h) * (err * err / err_acc).powf(0.25) / SAFE).clamp(FAC2, FAC1);
                    fac = fac.max(fac_gus);
                }
                self.accepted = Some((h, err.max(1e-2)));
                self.h = accepted_proposal(h / fac, h, self.h, self.last_rejected, clamped, self.h_max);
                self.last_rejected = false;
                self.stats.n_accepted += 1;

                self.cont = [
                    *y,
                    y1,
                    u1 * D21 + u2 * D22 + u3 * D23 + u4 * D24 + u5 * D25,
                    u1 * D31 + u2 * D32 + u3 * D33 + u4 * D34 + u5 * D35,
                ];
                self.t_old = t;
                self.h_old = t1 - t;
                // f at the new point: the next step's first stage and its Jacobian's base point.
                self.f0 = sys.rhs(t1, &y1);
                self.stats.n_rhs += 1;
                self.jac_ready = false;
                return Ok((t1, y1));
            }
            self.stats.n_rejected += 1;
            self.last_rejected = true;
            // (An infinite error has asked for the largest shrink, FAC1.)
            self.h = rejected_proposal(h, fac, err, t)?;
        }
    }

    fn dense(&self, t: f64) -> State<N> {
        // CONTRO: y(s) = y0 (1 - s) + s (y1 + (1 - s) (c2 + s c3)).
        let s = (t - self.t_old) / self.h_old;
        let s1 = 1.0 - s;
        let c = &self.cont;
        c[0] * s1 + (c[1] + (c[2] + c[3] * s) * s1) * s
    }

    fn derivative(&self) -> &State<N> {
        &self.f0
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_solve_with_row_pivoting_and_report_a_singular_matrix() {
        // A zero leading entry forces a row swap at the first step.
        let a = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 2.0, 1.0, -1.0, //
            3.0, -1.0, 0.5, 2.0, //
            1.0, 1.0, 4.0, 0.0, //
            -2.0, 0.5, 1.0, 5.0,
        ]);
        let x = State::<4>::new(1.0, -2.0, 0.5, 3.0);
        let got = Factors::new(a).expect("regular").solve(a * x);
        assert!((got - x).amax() < 1e-14, "{got:?}");
        let singular = SMatrix::<f64, 3, 3>::from_row_slice(&[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0]);
        assert!(Factors::new(singular).is_none());
    }
}

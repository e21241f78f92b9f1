//! Explicit Euler and classical RK4 with a fixed step.
//!
//! Steps stay on the grid t0 + n dt: a step cut short by an event or a time event is followed by
//! a short step back onto the grid, so the step sequence does not drift with the events (the
//! paper 001 integrated with Euler at a fixed 1/3200 ms on such a grid).
//! The interpolant inside a step is the step polynomial: linear for Euler (exactly what Euler
//! assumes), cubic Hermite from f at both ends for RK4 (f at the end is the next step's first
//! stage, so it costs nothing extra).

use super::{Stats, Stepper};
use crate::error::{SolveError, TimeUnit};
use crate::hybrid::system::{State, System};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixedKind {
    Euler,
    Rk4,
}

pub struct FixedStep<const N: usize> {
    kind: FixedKind,
    dt: f64,
    t_grid0: f64,
    /// The last step ended on the grid point t_grid0 + n dt at this time (the next one is n + 1):
    /// saves the floor of `next_grid_index` on every uncut step.
    on_grid: Option<(f64, f64)>,
    f0: State<N>,
    // The last accepted step, for the interpolant.
    t_old: f64,
    h_old: f64,
    y_old: State<N>,
    y_new: State<N>,
    f_old: State<N>,
    stats: Stats,
}

impl<const N: usize> FixedStep<N> {
    pub fn new(kind: FixedKind, dt: f64, t0: f64) -> Self {
        let z = State::<N>::zeros();
        FixedStep {
            kind,
            dt,
            t_grid0: t0,
            on_grid: None,
            f0: z,
            t_old: t0,
            h_old: 0.0,
            y_old: z,
            y_new: z,
            f_old: z,
            stats: Stats::default(),
        }
    }

    /// The index n + 1 of the next grid point t_grid0 + (n + 1) dt strictly after `t` (a point
    /// closer than 1e-9 dt counts as reached).
    fn next_grid_index(&self, t: f64) -> f64 {
        match self.on_grid {
            // The n that the floor below gives for a step that ended on grid point n.
            Some((t_on, n)) if t_on == t => n + 1.0,
            _ => ((t - self.t_grid0) / self.dt + 1e-9).floor() + 1.0,
        }
    }
}

impl<const N: usize> Stepper<N> for FixedStep<N> {
    fn restart<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, _span: f64) {
        self.f0 = sys.rhs(t, y);
        self.stats.n_rhs += 1;
    }

    // One right-hand side per step: the call and the returned state would cost as much as the step.
    #[inline(always)]
    fn step<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, t_limit: f64) -> Result<(f64, State<N>), SolveError> {
        let n = self.next_grid_index(t);
        let grid = self.t_grid0 + n * self.dt;
        let t1 = if grid >= t_limit { t_limit } else { grid };
        // Ending exactly on grid point n: the next step's index is n + 1 (the floor would say so
        // too, the point being within 1e-9 dt of n dt).
        self.on_grid = if t1 == grid { Some((t1, n)) } else { None };
        let h = t1 - t;
        if !(h > 0.0) {
            return Err(SolveError::StepTooSmall { t, h, unit: TimeUnit::Model });
        }
        let k1 = self.f0;
        let y1 = match self.kind {
            FixedKind::Euler => y + k1 * h,
            FixedKind::Rk4 => {
                let k2 = sys.rhs(t + 0.5 * h, &(y + k1 * (0.5 * h)));
                let k3 = sys.rhs(t + 0.5 * h, &(y + k2 * (0.5 * h)));
                let k4 = sys.rhs(t1, &(y + k3 * h));
                self.stats.n_rhs += 3;
                y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
            }
        };
        if !y1.iter().all(|v| v.is_finite()) {
            // A finite state whose slope is a number (it may have overflowed to infinity on the
            // way) stepped to NaN / infinity: the steps have amplified the state beyond the
            // method's stability region (docs/numerics.md, "Fixed steps"). A NaN slope is the
            // model's own.
            let grown = y.iter().all(|v| v.is_finite()) && !k1.iter().any(|v| v.is_nan());
            return Err(if grown {
                SolveError::UnstableStep { t: t1, h, unit: TimeUnit::Model }
            } else {
                SolveError::NonFinite { t: t1, unit: TimeUnit::Model }
            });
        }
        self.t_old = t;
        self.h_old = h;
        self.y_old = *y;
        if self.kind == FixedKind::Rk4 {
            // (Euler's interpolant recomputes y1 = y_old + f_old h: the same operations.)
            self.y_new = y1;
        }
        self.f_old = k1;
        self.f0 = sys.rhs(t1, &y1);
        self.stats.n_rhs += 1;
        self.stats.n_steps += 1;
        self.stats.n_accepted += 1;
        Ok((t1, y1))
    }

    fn dense(&self, t: f64) -> State<N> {
        let s = (t - self.t_old) / self.h_old;
        match self.kind {
            FixedKind::Euler => {
                let y_new = self.y_old + self.f_old * self.h_old;
                self.y_old + (y_new - self.y_old) * s
            }
            FixedKind::Rk4 => {
                // Cubic Hermite on [t_old, t_old + h] from y and f at both ends, written as
                // y_old + (y_new - y_old) h01 + ... (h00 = 1 - h01): a component that does not move
                // (y_new = y_old, f = 0) interpolates to exactly its value, not to within a few ulp.
                let h = self.h_old;
                let s2 = s * s;
                let s3 = s2 * s;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                self.y_old + (self.y_new - self.y_old) * h01 + self.f_old * (h10 * h) + self.f0 * (h11 * h)
            }
        }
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

    /// y0' = 1, y1' = 0: the second component stays at a value no sum of weights reproduces.
    struct OneMoving;

    impl System<2> for OneMoving {
        fn rhs(&self, _t: f64, _y: &State<2>) -> State<2> {
            State::<2>::new(1.0, 0.0)
        }
    }

    /// y' = -k y: stable for explicit Euler only while k h < 2.
    struct Decay(f64);

    impl System<1> for Decay {
        fn rhs(&self, _t: f64, y: &State<1>) -> State<1> {
            State::<1>::new(-self.0 * y[0])
        }
    }

    #[test]
    fn a_step_beyond_the_stability_limit_is_reported_as_unstable() {
        // k h = 10: each Euler step multiplies y by -9, so y overflows after ~320 steps.
        let mut st = FixedStep::<1>::new(FixedKind::Euler, 1e-3, 0.0);
        let (mut t, mut y) = (0.0, State::<1>::new(1.0));
        st.restart(&Decay(1e4), t, &y, 10.0);
        let err = loop {
            match st.step(&Decay(1e4), t, &y, 10.0) {
                Ok((t1, y1)) => (t, y) = (t1, y1),
                Err(e) => break e,
            }
        };
        assert!(matches!(err, SolveError::UnstableStep { h, .. } if (h - 1e-3).abs() < 1e-15), "{err:?}");
        assert!(err.to_string().contains("dt = 1.000e-3"), "{err}");
        // Within the limit (k h = 1) the same decay stays finite.
        let mut st = FixedStep::<1>::new(FixedKind::Euler, 1e-4, 0.0);
        let (mut t, mut y) = (0.0, State::<1>::new(1.0));
        st.restart(&Decay(1e4), t, &y, 0.1);
        for _ in 0..1000 {
            (t, y) = st.step(&Decay(1e4), t, &y, 0.1).unwrap();
        }
        assert!(y[0].is_finite());
    }

    #[test]
    fn a_component_that_does_not_move_interpolates_to_itself() {
        let held = 0.010880624896477805; // a value whose Hermite weights round to 1 ulp off
        for kind in [FixedKind::Euler, FixedKind::Rk4] {
            let mut st = FixedStep::<2>::new(kind, 0.1, 0.0);
            let y0 = State::<2>::new(0.0, held);
            st.restart(&OneMoving, 0.0, &y0, 1.0);
            let (t1, y1) = st.step(&OneMoving, 0.0, &y0, 1.0).unwrap();
            assert_eq!(y1[1], held);
            for k in 0..=1000 {
                let y = st.dense(t1 * k as f64 / 1000.0);
                assert_eq!(y[1], held, "{kind:?} at {k}/1000");
            }
        }
    }
}

//! The closing phase in closed form (paper 001, eq. 10 after the pulse; spec/gas-injector.md,
//! "Equations").
//!
//! After the pulse end the coil current is zero at once (paper section 1, "instantaneous drop"),
//! so in free flight the needle obeys a linear ODE with constant coefficients: eq. 10 with I = 0
//! on the "-" branch, `gap_dependent_force` included (`ClosingLaw` in [`super::model`]):
//!
//! ```text
//! X'' + 2 zeta X' + k X = C_s,    k = 1 - (g1-)^2 g,    C_s = (g1-)^2 - g3 P + g5 - g4 s
//! ```
//!
//! (s = +1 / -1 the direction of motion, a discrete mode; g the gap gain, 0 when off). With
//! X_p = C_s / k, Y0 = X0 - X_p, lambda = zeta^2 - k and the basis p = e^(-zeta t) C(t),
//! q = e^(-zeta t) S(t), where (C, S) = (cos wt, sin(wt) / w) with w^2 = -lambda (underdamped),
//! (1, t) (critical), (cosh mu t, sinh(mu t) / mu) with mu^2 = lambda (overdamped):
//!
//! ```text
//! X(t)  = X_p + Y0 (p + zeta q) + V0 q
//! X'(t) = V0 (p - zeta q) - k Y0 q                                   (q' = p - zeta q, p' = lambda q - zeta p)
//! integral_0^t X = X_p t - (X'(t) - V0 + 2 zeta (X(t) - X0)) / k     (the ODE integrated once)
//! ```
//!
//! The flow integrand of eq. 16 is X, or min(1, X / (1 - s)) with `lift_saturated_flow`; the
//! flight stays in [0, 1], so the integral of each piece follows from the line above.
//!
//! Events. The zeros of X' are closed-form (tan(wt) = w V0 / (zeta V0 + k Y0), or the tanh /
//! linear analogue), and between two consecutive zeros X is monotone: each level (the seat
//! X = 0, the lift stop X = 1, the saturation lift 1 - s) is crossed at most once there, and the
//! values at the interval ends decide whether it is. That handles grazing exactly: a damped
//! sinusoid whose extremum touches a stop reaches it if and only if the extremum is at or beyond
//! it, and no crossing can hide between two samples. The crossing itself is located inside its
//! monotone bracket by safeguarded Halley iteration on the analytic X (X' and X'' are exact), to
//! machine precision.
//!
//! Rules. Every event is applied by the model's own `apply_event` (the same code as on the
//! numerical path): impact restitution X'+ = -sqrt(xi) X'- per stop (eq. 12, `xi_seat_delta` at
//! the seat), rest when the rebound is slower than `REST_SPEED` (or its flight shorter than 100
//! event resolutions; the closed form is exact, so the fixed-step rule of explicit Euler does not
//! apply here), Karnopp stick at X' = 0 while |F| <= g4, resting on the lift stop while
//! F >= -g4 (spec/gas-injector.md, "Friction"), and the run ends when the needle rests on the
//! seat. The time resolution and the Zeno guard are the driver's ([`EventClock`]). A needle that
//! rests on the lift stop or sticks never moves again (the forces are constant): that is the
//! closing-horizon error, as on the numerical path.
//!
//! Where it does not apply (see `GasInjector::closing_law`): `eddy_current_lag` and
//! `current_decay` add exponentially decaying forcing (and, with the gap gain, a time-varying
//! stiffness); the flights would still have closed forms, but the velocity zeros would not, and
//! with them goes the exact isolation of the events above (the lagged force can also lift the
//! needle off the seat again). `rail_pressure_drop` couples the flow back into the force, and user
//! terms are arbitrary. Those closing phases are integrated.
//!
//! Code: [`oscillator`] (the homogeneous basis), [`flight`] (one flight and its walk over its
//! monotone intervals), [`flow`] (the flow over a flight and its report).
//!
//! Output. An observer that wants steps (a trajectory recorder) gets each monotone piece of a
//! flight in sub-steps of at most [`TRACE_STEP`], with the closed form as the interpolant, so
//! dense samples inside the closing phase are exact. Reported lifts are clipped to [0, 1] and
//! the reported mass is kept non-decreasing: the closed form's rounding is ~1 ulp of |X_p|.

mod flight;
mod flow;
mod oscillator;

use super::model::{idx, ClosingLaw, GasInjector};
use crate::error::SolveError;
use crate::hybrid::contact::{Motion, Stop};
use crate::hybrid::system::{EventCtx, Observer, State, System};
use crate::solver::{integrate, EventClock, Method, Options, Solution, Stats};
use flight::{walk, Flight, Point};
use flow::{for_each_piece, report};
use oscillator::Oscillator;

/// Smallest stiffness k = 1 - (g1-)^2 g handled in closed form. Below it (a remanent force that
/// nearly cancels the spring, or overcomes it) X_p = C / k grows and the closed form's rounding
/// with it; the closing phase is then integrated numerically.
pub const K_MIN: f64 = 1e-2;

/// Longest sub-step (theta units) of a flight handed to an observer that records steps (0.02 theta =
/// 29 us: a smooth trace of the closing bounces).
pub const TRACE_STEP: f64 = 0.02;

/// The closing phase of `sys` from the pulse end at `t` (its reset already applied) to the rest
/// on the seat, in closed form. None when the closed form does not apply (see
/// [`GasInjector::closing_law`]): the caller integrates numerically. `t_end` is the closing
/// horizon; `method` integrates the remainder numerically in the one case the closed form does
/// not model (a flight that starts at rest against its own direction: the mode machine never
/// produces it after the pulse).
pub(super) fn close<O: Observer<6>>(
    sys: &mut GasInjector,
    t: f64,
    y: &State<6>,
    t_end: f64,
    method: Method,
    opts: &Options,
    obs: &mut O,
) -> Option<Result<Solution<6>, SolveError>> {
    let law = sys.closing_law()?;
    Some(run(sys, &law, t, *y, t_end, method, opts, obs))
}

#[allow(clippy::too_many_arguments)]
fn run<O: Observer<6>>(
    sys: &mut GasInjector,
    law: &ClosingLaw,
    t0: f64,
    y0: State<6>,
    t_end: f64,
    method: Method,
    opts: &Options,
    obs: &mut O,
) -> Result<Solution<6>, SolveError> {
    let osc = Oscillator::new(law.zeta, law.k);
    let mut clock = EventClock::new(opts, t0, t_end);
    let mut stats = Stats::default();
    let (mut t, mut y) = (t0, y0);
    let mut pts: Vec<Point> = Vec::with_capacity(8);
    let wants_steps = obs.wants_steps();
    loop {
        let s = match sys.motion() {
            Motion::Free(s) => s as f64,
            Motion::Resting(Stop::Lower) => {
                stats.n_events = clock.n_events();
                return Ok(Solution { t, y, stopped_by_event: true, stats });
            }
            // Resting on the lift stop or stuck: the forces are constant after the pulse, so
            // the needle never moves again (the closing horizon runs out).
            _ => {
                stats.n_events = clock.n_events();
                return Ok(Solution { t: t_end, y, stopped_by_event: false, stats });
            }
        };
        let fl = Flight::new(osc, law.c0 - law.g4 * s, y[idx::LIFT], y[idx::VELOCITY]);
        if y[idx::VELOCITY] == 0.0 {
            let a = fl.acceleration(y[idx::LIFT], 0.0);
            if s * a < 0.0 {
                // Not a state the mode machine leaves after the pulse (Karnopp would hold it for
                // ever): integrate the rest numerically, with the same rules.
                return numerical(sys, t, y, t_end, method, opts, obs, &clock, &stats);
            }
        }
        let slots = sys.flight_slots();
        let Some(k) = walk(&fl, &slots, t_end - t, &mut pts) else {
            stats.n_events = clock.n_events();
            return Ok(Solution { t: t_end, y, stopped_by_event: false, stats });
        };
        // The flow over the flight, piece by piece.
        let mut q = y[idx::FLOW_INTEGRAL];
        for_each_piece(&fl, &pts, law, |a, b, area| {
            // The true integrand is >= 0; a piece near a stop may come out -1e-16 by rounding.
            let q_b = q + area.integral(&fl, &a, &b).max(0.0);
            if wants_steps {
                report(obs, &fl, &|_, _| {}, t, &y, a, b, area, q, q_b);
            }
            q = q_b;
        });
        let e = pts[pts.len() - 1];
        let t_ev = t + e.t;
        y[idx::LIFT] = e.x.clamp(0.0, 1.0);
        y[idx::VELOCITY] = e.v;
        y[idx::FLOW_INTEGRAL] = q;
        stats.n_steps += 1;
        stats.n_accepted += 1;
        clock.count(t_ev)?;
        let ctx = EventCtx { fixed_step: None, time_resolution: clock.time_resolution(t_ev) };
        let before = y;
        let out = sys.apply_event(k, t_ev, &mut y, &ctx);
        obs.event(t_ev, out.label, &before, &y);
        t = t_ev;
        if out.stop {
            stats.n_events = clock.n_events();
            return Ok(Solution { t, y, stopped_by_event: true, stats });
        }
    }
}

/// Integrate the rest of the closing phase from (t, y) with the run's method.
#[allow(clippy::too_many_arguments)]
fn numerical<O: Observer<6>>(
    sys: &mut GasInjector,
    t: f64,
    y: State<6>,
    t_end: f64,
    method: Method,
    opts: &Options,
    obs: &mut O,
    clock: &EventClock,
    stats: &Stats,
) -> Result<Solution<6>, SolveError> {
    let mut sol = integrate(sys, t, y, t_end, method, opts, obs)?;
    sol.stats.n_events += clock.n_events();
    sol.stats.n_steps += stats.n_steps;
    sol.stats.n_accepted += stats.n_accepted;
    Ok(sol)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bounce cascade's accumulation, exactly: undamped (zeta = 0) and frictionless (g4 = 0),
    /// after a 6 ms pulse the needle rests on the lift stop; it drops as X = X_p + (1 - X_p) cos t
    /// to the seat (speed v1 = (1 - X_p) sin T0 at cos T0 = -X_p / (1 - X_p)), and every rebound at
    /// speed v flies X = X_p (1 - cos t) + v sin t for T = 2 atan(v / |X_p|) and comes back at the
    /// same speed (energy is conserved), with integral X_p (T - sin T) + v (1 - cos T). The
    /// cascade rebounds at e v_n while that is above `REST_SPEED`, then rests.
    #[test]
    fn a_bounce_cascade_accumulates_exactly() {
        use super::super::chart::{simulate, Closing, RunConfig};
        use super::super::effects::GasEffects;
        use super::super::model::REST_SPEED;
        use super::super::params::DimensionlessParams;
        let d = DimensionlessParams { zeta: 0.0, g4: 0.0, ..DimensionlessParams::paper() };
        let p = 9e5;
        let m = GasInjector::new(&d, &GasEffects::none(), p).unwrap();
        let cfg = RunConfig { closing: Closing::Analytic, ..RunConfig::default() };
        let inj = simulate(&m, 6.0, &[], &cfg).unwrap();
        let k0 = inj.events.iter().position(|e| e.label == "pulse_end").unwrap();
        let pe = &inj.events[k0];
        assert_eq!((pe.lift_after, pe.velocity_after_m_s), (1.0, 0.0), "resting on the lift stop at the pulse end");
        let j = inj.trajectory.t_s.iter().position(|&t| t == pe.t_s).unwrap();
        let q_open_mg = inj.trajectory.mass_mg[j];

        let xp = -d.g3 * p / d.conditions.ambient_pressure + d.g5; // c0 / k with g1- = 0
        let t0 = (-xp / (1.0 - xp)).acos();
        let mut total = xp * t0 + (1.0 - xp) * t0.sin();
        let e = d.xi.sqrt();
        let mut v = (1.0 - xp) * t0.sin();
        let mut impacts = 0;
        while e * v > REST_SPEED {
            v *= e;
            let tt = 2.0 * (v / -xp).atan();
            total += xp * (tt - tt.sin()) + v * (1.0 - tt.cos());
            impacts += 1;
        }
        let expected = q_open_mg + d.mass_scale(p) * 1e6 * total;
        let closing: Vec<&str> = inj.events[k0 + 1..].iter().map(|e| e.label).collect();
        assert_eq!(closing.iter().filter(|l| **l == "impact_seat").count(), impacts);
        assert_eq!(closing.last(), Some(&"rest_seat"));
        assert!((inj.mass_mg - expected).abs() < 1e-12 * expected, "{} vs {expected}", inj.mass_mg);
    }
}

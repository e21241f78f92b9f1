//! The closing phase in closed form (paper 001, eq. 10 after the pulse; docs/models/gas.md,
//! "Equations"; docs/effects.md for the effects).
//!
//! After the pulse end the supply is off, and in free flight the needle obeys a linear ODE: eq. 10
//! with the coil's force F_em(t) on the right-hand side (`ClosingLaw` in [`super::model`]):
//!
//! ```text
//! X'' + 2 zeta X' + k X = F_em(t) - g3 P + g5 - g4 s
//! ```
//!
//! (s = +1 / -1 the direction of motion, a discrete mode). Without `eddy_current_lag` and
//! `current_decay` the current is zero at once (paper section 1, "instantaneous drop"), so
//! F_em = (g1-)^2 (1 + g X) is constant but for the gap gain g of `gap_dependent_force`, which
//! goes into the stiffness k = 1 - (g1-)^2 g: constant coefficients, the case of `flight`
//! (`Flight`: the basis of `oscillator`, turns in closed form). With them, F_em(t) is a sum
//! of decaying exponentials of the time since the segment's start (`drive`: the lagged force
//! F = g1^2 + (F_0 - g1^2) e^(-t / tau_e), the decaying current's
//! (g1 + g2 I_0 e^(-t / tau_off))^2, and that filtered by the lag when both are on), and
//!
//! ```text
//! X'' + 2 zeta X' + k X = c + sum_j a_j e^(-r_j t)
//! ```
//!
//! has a closed-form solution and flow integral too (`forced`), but its velocity's zeros are no
//! longer closed form. They are isolated exactly by the generalised Rolle theorem (`expsum`):
//! removing the exponentials one by one, (D + r_j), leaves a damped oscillation whose zeros are
//! closed form, and each level's zeros bracket those of the level before, so every turn of X is
//! found in its own bracket and refined to machine precision. A term whose whole effect on the
//! lift from a segment's start on is below 1e-17 (`drive::NEGLIGIBLE_LIFT`) is left out of
//! the needle's forcing (the coil's states still follow it exactly): once all are, the flights
//! are those of a constant force again.
//!
//! Events. Between two consecutive zeros of X', X is monotone: each level (the seat X = 0, the
//! lift stop X = 1, the saturation lift 1 - s) is crossed at most once there, and the values at
//! the interval ends decide whether it is. That handles grazing exactly: a flight whose extremum
//! touches a stop reaches it if and only if the extremum is at or beyond it, and no crossing can
//! hide between two samples. The crossing itself is located inside its monotone bracket by
//! safeguarded Halley iteration on the analytic X (X' and X'' are exact), to machine precision.
//! A needle at rest (on a stop, or stuck) under a decaying force has event functions that are
//! sums of exponentials of time (the release margins, the slip margins, the lagged force's peak
//! F_static(I) - F): their first crossings come from the same chain; the branch switch of a
//! decaying current ("+" to "-" where I falls through I_g) is a time event in closed form.
//!
//! Rules. Every event is applied by the model's own `apply_event` (the same code as on the
//! numerical path): impact restitution X'+ = -sqrt(xi) X'- per stop (eq. 12, `xi_seat_delta` at
//! the seat), rest when the rebound is slower than `REST_SPEED` or the next flight's first leg
//! shorter than one instant of the Zeno guard, with the rest of the cascade summed in closed form
//! (`hybrid::contact::Cascade`; the closed form is exact, so the fixed-step rules of RK4 and
//! explicit Euler do not
//! apply here), Karnopp stick at X' = 0 while |F| <= g4, resting on the lift stop while
//! F >= -g4 (docs/models/gas.md, "Equations"), the closed-seat release (eq. 17: on the seat
//! min(F_em - F_em(I0), F_net - g4) > 0, which a decaying current or a lagged force may still
//! reach after the pulse), the branch switch, and the run ends when the needle rests on the seat
//! with nothing left to lift it (`can_stop`, and the lagged force's peak). Event functions are
//! taken on their pre-crossing side, as by the numerical driver; a flight that starts at rest
//! against its own direction (a release or a slip on its pre-crossing side) is held, as by
//! Karnopp's rule in `Contact::acceleration`, until its force turns. The time resolution and the
//! Zeno guard are the driver's ([`EventClock`]). Under a constant force a needle that rests on
//! the lift stop or sticks never moves again: that is the closing-horizon error, as on the
//! numerical path.
//!
//! Where it does not apply, the closing phase (from the point where it stops applying) is
//! integrated numerically with the run's method (`GasInjector::closing_law`, and here):
//! - `rail_pressure_drop` couples the flow back into the force; user terms are arbitrary;
//! - `gap_dependent_force` with `eddy_current_lag` or `current_decay`: the stiffness
//!   1 - F_em(t) g varies with time;
//! - a forcing rate within 1 % of a decay rate of the needle (|D(r)| < 1e-2 (r^2 + k),
//!   `forced::RESONANCE_GAP`; only overdamped or nearly critical needles have real ones), or a
//!   current rate within 1 % of the lag's (tau_off = tau_e or 2 tau_e,
//!   `drive::LAG_RESONANCE_GAP`): the closed form's amplitudes grow without bound there;
//! - a stiffness below [`K_MIN`];
//! - states the mode machine does not produce after the pulse: a flight at rest against its own
//!   direction that nothing holds; a hold by friction that the force breaks the other way; a
//!   needle on the seat that the lagged force can still lift but does not within the horizon
//!   (its force converges to its limit, and the numerical path ends the run when it does so to
//!   rounding).
//!
//! Output. An observer that wants steps (a trajectory recorder) gets each monotone piece of a
//! flight in sub-steps of at most [`TRACE_STEP`], with the closed form as the interpolant, so
//! dense samples inside the closing phase are exact; rests under a decaying coil force too (the
//! current and the lagged force move). Reported lifts are clipped to [0, 1] and the reported
//! mass is kept non-decreasing: the closed form's rounding is ~1 ulp of |X_p|.

mod drive;
mod expsum;
mod flight;
mod flow;
mod forced;
mod oscillator;

use super::model::{idx, ClosingLaw, GasInjector};
use crate::error::SolveError;
use crate::hybrid::contact::{Motion, Stop};
use crate::hybrid::system::{EventCtx, Observer, State, System};
use crate::solver::{integrate, EventClock, Method, Options, Solution, Stats};
use drive::Coil;
use expsum::{first_crossing, ExpSum};
use flight::{walk, Flight, FlightPath, Point};
use flow::{for_each_piece, report};
use forced::{walk_forced, ForcedFlight, Forcing};
use oscillator::Oscillator;

/// Smallest stiffness k = 1 - (g1-)^2 g handled in closed form. Below it (a remanent force that
/// nearly cancels the spring, or overcomes it) X_p = C / k grows and the closed form's rounding
/// with it; the closing phase is then integrated numerically.
pub const K_MIN: f64 = 1e-2;

/// Longest sub-step (theta units) of a flight handed to an observer that records steps (0.02 theta =
/// 29 us: a smooth trace of the closing bounces).
pub const TRACE_STEP: f64 = 0.02;

/// A run of holds (a flight at rest against its direction, held until its force turns) longer
/// than this without an event is left to the integrator: each hold ends on the post-crossing side
/// of its force's zero, so the next flight should start with its force turned.
const MAX_HOLDS: usize = 8;

/// The closing phase of `sys` from the pulse end at `t` (its reset already applied) to the rest
/// on the seat, in closed form. None when the closed form does not apply (see
/// [`GasInjector::closing_law`]): the caller integrates numerically. `t_end` is the closing
/// horizon; `method` integrates the remainder numerically where the closed form stops (module
/// docs).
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

/// How a segment of the closing phase (a flight, a rest, a hold) ends.
#[derive(Clone, Copy, Debug)]
enum End {
    /// Event slot `k` at local time `tau`, with the needle's lift, velocity and flow state there.
    Event { k: usize, tau: f64, x: f64, v: f64, q: f64 },
    /// A hold is over at `tau` (no event), with the flow state there: the mode goes on.
    Resume { tau: f64, q: f64 },
    /// Nothing happens within the closing horizon.
    Horizon,
    /// The closed form stops here (module docs): integrate from the segment's start.
    Numerical,
}

/// What a segment needs besides the model: the law, where it starts, the span left, scratch
/// space, the observer.
struct Segment<'a, O: Observer<6>> {
    law: &'a ClosingLaw,
    osc: Oscillator,
    /// Global time and state at the segment's start.
    t: f64,
    y: State<6>,
    /// Local time left to the closing horizon.
    span: f64,
    obs: &'a mut O,
    wants_steps: bool,
    pts: &'a mut Vec<Point>,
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
    if law.drive.is_some() {
        return run_driven(sys, law, t0, y0, t_end, method, opts, obs);
    }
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
        t = t_ev;
        if apply_closed_event(sys, k, t, &mut y, &mut clock, &mut stats, obs)? {
            return Ok(Solution { t, y, stopped_by_event: true, stats });
        }
    }
}

/// One event of a closed-form segment, applied by the model's own rules as on the numerical path
/// (the step it ends is counted, the Zeno guard sees it); true when the run ends there.
fn apply_closed_event<O: Observer<6>>(
    sys: &mut GasInjector,
    k: usize,
    t_ev: f64,
    y: &mut State<6>,
    clock: &mut EventClock,
    stats: &mut Stats,
    obs: &mut O,
) -> Result<bool, SolveError> {
    stats.n_steps += 1;
    stats.n_accepted += 1;
    clock.count(t_ev)?;
    let ctx = EventCtx::exact(clock.time_resolution(t_ev));
    let before = *y;
    let out = sys.apply_event(k, t_ev, y, &ctx);
    obs.event(t_ev, out.label, &before, y);
    if out.stop {
        stats.n_events = clock.n_events();
    }
    Ok(out.stop)
}

/// The closing phase under a decaying coil force (`eddy_current_lag`, `current_decay`): one
/// segment (a flight, a rest, a hold) after the other, each from the coil's state at its start.
#[allow(clippy::too_many_arguments)]
fn run_driven<O: Observer<6>>(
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
    let mut pts = Vec::with_capacity(8);
    let wants_steps = obs.wants_steps();
    let mut seg = Segment { law, osc, t, y, span: t_end - t, obs, wants_steps, pts: &mut pts };
    let mut holds = 0;
    let c_gas = law.drive.map_or(0.0, |d| d.c_gas);
    loop {
        let coil = match law.drive.and_then(|d| Coil::new(&d, sys.branch(), &y)) {
            Some(c) if !c.resonates(&osc) => c,
            _ => return numerical(sys, t, y, t_end, method, opts, seg.obs, &clock, &stats),
        };
        (seg.t, seg.y, seg.span) = (t, y, t_end - t);
        let end = match sys.motion() {
            Motion::Free(s) if coil.is_constant() => {
                let s = s as f64;
                seg.fly(sys, s, &Flight::new(osc, coil.f_inf() + c_gas - law.g4 * s, y[idx::LIFT], y[idx::VELOCITY]), &coil)
            }
            Motion::Free(s) => seg.fly_forced(sys, s as f64, &coil),
            motion => seg.rest(sys, motion, &coil),
        };
        match end {
            End::Horizon => {
                stats.n_events = clock.n_events();
                return Ok(Solution { t: t_end, y, stopped_by_event: false, stats });
            }
            End::Numerical => return numerical(sys, t, y, t_end, method, opts, seg.obs, &clock, &stats),
            End::Resume { tau, q } => {
                holds += 1;
                if holds > MAX_HOLDS {
                    return numerical(sys, t, y, t_end, method, opts, seg.obs, &clock, &stats);
                }
                y[idx::FLOW_INTEGRAL] = q;
                coil.advance(tau, &mut y);
                t += tau;
            }
            End::Event { k, tau, x, v, q } => {
                holds = 0;
                let t_ev = t + tau;
                y[idx::LIFT] = x.clamp(0.0, 1.0);
                y[idx::VELOCITY] = v;
                y[idx::FLOW_INTEGRAL] = q;
                coil.advance(tau, &mut y);
                t = t_ev;
                if apply_closed_event(sys, k, t, &mut y, &mut clock, &mut stats, seg.obs)? {
                    return Ok(Solution { t, y, stopped_by_event: true, stats });
                }
            }
        }
    }
}

/// Integrate the rest of the closing phase from (t, y) with the run's method (module docs).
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

impl<'a, O: Observer<6>> Segment<'a, O> {
    /// A flight under a constant force: the coil's terms are negligible from here on (they only
    /// set the reported current and lagged force).
    fn fly(&mut self, sys: &GasInjector, s: f64, fl: &Flight, coil: &Coil) -> End {
        let y = self.y;
        if y[idx::VELOCITY] == 0.0 && s * fl.acceleration(y[idx::LIFT], 0.0) < 0.0 {
            return self.hold(sys, s, coil);
        }
        let Some(k) = walk(fl, &sys.flight_slots(), self.span, self.pts) else {
            return End::Horizon;
        };
        self.flow_to_event(fl, coil, k)
    }

    /// A flight under the coil's decaying force, up to its first event or the branch switch.
    fn fly_forced(&mut self, sys: &GasInjector, s: f64, coil: &Coil) -> End {
        let f = coil.forcing(self.law.g4 * s);
        match f.n {
            // No decaying term left, but a branch switch to come (a current with g2 = 0).
            0 => self.fly_forced_with::<1>(sys, s, coil, &f),
            1 => self.fly_forced_with::<2>(sys, s, coil, &f),
            2 => self.fly_forced_with::<3>(sys, s, coil, &f),
            _ => self.fly_forced_with::<4>(sys, s, coil, &f),
        }
    }

    /// [`Self::fly_forced`] with L - 1 forcing rates.
    fn fly_forced_with<const L: usize>(&mut self, sys: &GasInjector, s: f64, coil: &Coil, f: &Forcing) -> End {
        let (x0, v0) = (self.y[idx::LIFT], self.y[idx::VELOCITY]);
        let Some(fl) = ForcedFlight::<L>::new(self.osc, f, x0, v0) else {
            return End::Numerical;
        };
        if v0 == 0.0 && s * fl.start_acceleration() < 0.0 {
            return self.hold(sys, s, coil);
        }
        let t_branch = coil.t_branch().filter(|&tb| tb <= self.span);
        match walk_forced(&fl, &sys.flight_slots(), t_branch.unwrap_or(self.span), self.pts) {
            Some(k) => self.flow_to_event(&fl, coil, k),
            None => match (t_branch, sys.branch_slot()) {
                (Some(tb), Some(k)) => {
                    if self.pts.last().is_none_or(|p| p.t < tb) {
                        self.pts.push(fl.at(tb));
                    }
                    self.flow_to_event(&fl, coil, k)
                }
                _ => End::Horizon,
            },
        }
    }

    /// The flow over the flight's monotone intervals in `pts` (the last one ends at the event),
    /// reported to the observer, and the event `k` there.
    #[inline]
    fn flow_to_event<F: FlightPath>(&mut self, fl: &F, coil: &Coil, k: usize) -> End {
        let (t, y) = (self.t, self.y);
        let wants_steps = self.wants_steps;
        let obs = &mut *self.obs;
        let fill = |tau: f64, s: &mut State<6>| coil.advance(tau, s);
        let mut q = y[idx::FLOW_INTEGRAL];
        for_each_piece(fl, self.pts, self.law, |a, b, area| {
            // The true integrand is >= 0; a piece near a stop may come out -1e-16 by rounding.
            let q_b = q + area.integral(fl, &a, &b).max(0.0);
            if wants_steps {
                report(obs, fl, &fill, t, &y, a, b, area, q, q_b);
            }
            q = q_b;
        });
        let e = self.pts[self.pts.len() - 1];
        End::Event { k, tau: e.t, x: e.x, v: e.v, q }
    }

    /// A flight at rest against its own direction s: a release or a slip taken on its
    /// pre-crossing side leaves the force a hair short of moving the needle. Karnopp's rule
    /// (`Contact::acceleration`) holds it there while the stop it leaves or static friction
    /// holds it, until the force turns; the flight then starts on the post-crossing side of that
    /// zero. The branch switch may come first.
    fn hold(&mut self, sys: &GasInjector, s: f64, coil: &Coil) -> End {
        let (x, g4) = (self.y[idx::LIFT], self.law.g4);
        // The model's own acceleration there (its right-hand side applies Karnopp's rule).
        let karnopp = sys.rhs(self.t, &self.y)[idx::VELOCITY];
        if s * karnopp < 0.0 {
            // Nothing holds it: it would move against its direction (module docs).
            return End::Numerical;
        }
        let by_stop = (s > 0.0 && x <= 0.0) || (s < 0.0 && x >= 1.0);
        let applied = coil.applied_at_rest(x, self.law.k);
        let t_branch = coil.t_branch().filter(|&tb| tb <= self.span);
        let span = t_branch.unwrap_or(self.span);
        // s F - g4 turns positive: the needle moves. Clear of the rounding of its terms, so that
        // the flight from there starts with its force turned.
        let go_margin = applied.scaled(s).plus(-g4);
        let rounding = 16.0 * f64::EPSILON * go_margin.c[..go_margin.n].iter().map(|c| c.abs()).sum::<f64>();
        let go = first_crossing(self.osc, &go_margin.plus(-rounding), true, span).map(|(_, post)| post);
        if !by_stop {
            // Held by friction alone: a force that swings past -g4 s first would move it the other way.
            let broken = first_crossing(self.osc, &applied.scaled(-s).plus(-g4), true, span).map(|(pre, _)| pre);
            if broken.is_some_and(|b| go.is_none_or(|g| b < g)) {
                return End::Numerical;
            }
        }
        match (go, t_branch.zip(sys.branch_slot())) {
            (Some(tau), branch) if branch.is_none_or(|(tb, _)| tau < tb) => {
                let q = self.report_rest(coil, tau);
                End::Resume { tau, q }
            }
            (_, Some((tb, k))) => self.rest_event(coil, k, tb),
            _ => End::Horizon,
        }
    }

    /// A needle at rest (on a stop, or stuck) under the coil's decaying force: the first of its
    /// release or slip margins, the lagged force's peak, and the branch switch (module docs).
    fn rest(&mut self, sys: &GasInjector, motion: Motion, coil: &Coil) -> End {
        let (x, g4) = (self.y[idx::LIFT], self.law.g4);
        let t_branch = coil.t_branch().filter(|&tb| tb <= self.span);
        let span = t_branch.unwrap_or(self.span);
        let applied = coil.applied_at_rest(x, self.law.k);
        let osc = self.osc;
        let slots = sys.closing_slots();
        let mut first: Option<(f64, usize)> = t_branch.zip(slots.branch);
        let mut watch = |slot: Option<usize>, g: Option<ExpSum>, rising: bool| {
            if let (Some(k), Some(g)) = (slot, g) {
                if let Some((pre, _)) = first_crossing(osc, &g, rising, span) {
                    if first.is_none_or(|(t, _)| pre < t) {
                        first = Some((pre, k));
                    }
                }
            }
        };
        // The margins of `GasInjector::forces`, rising through 0; the peak falling (`Slot`).
        match motion {
            Motion::Resting(Stop::Lower) => {
                watch(slots.release, Some(coil.seat_margin(g4)), true);
                watch(slots.force_peak, coil.peak(), false);
            }
            Motion::Resting(Stop::Upper) => watch(slots.release, Some(applied.scaled(-1.0).plus(-g4)), true),
            Motion::Stuck => {
                watch(slots.slip_up, Some(applied.plus(-g4)), true);
                watch(slots.slip_down, Some(applied.scaled(-1.0).plus(-g4)), true);
            }
            Motion::Free(_) => return End::Numerical, // not a rest (never called so)
        }
        match first {
            Some((tau, k)) => self.rest_event(coil, k, tau),
            // On the seat with the lagged force still able to lift the needle (module docs).
            None if motion == Motion::Resting(Stop::Lower) => End::Numerical,
            None => End::Horizon,
        }
    }

    /// Event `k` at local time `tau` of a needle at rest.
    fn rest_event(&mut self, coil: &Coil, k: usize, tau: f64) -> End {
        let q = self.report_rest(coil, tau);
        End::Event { k, tau, x: self.y[idx::LIFT], v: self.y[idx::VELOCITY], q }
    }

    /// The flow state after a rest of local length `tau` (the needle still at its lift, eq. 16:
    /// the area factor X, or min(1, X / (1 - s)), times tau), reported with the coil's states
    /// moving to an observer that records steps, in sub-steps of at most [`TRACE_STEP`].
    fn report_rest(&mut self, coil: &Coil, tau: f64) -> f64 {
        let (t, y) = (self.t, self.y);
        let x = y[idx::LIFT];
        let area = if self.law.saturation.is_some() { (x * self.law.area_gain).min(1.0) } else { x };
        let q0 = y[idx::FLOW_INTEGRAL];
        if !self.wants_steps || !(tau > 0.0) {
            return q0 + area * tau;
        }
        let state = |tg: f64| {
            let mut s = y;
            let tau_g = (tg - t).max(0.0).min(tau);
            s[idx::FLOW_INTEGRAL] = q0 + area * tau_g;
            coil.advance(tau_g, &mut s);
            s
        };
        let n = (tau / TRACE_STEP).ceil().max(1.0) as usize;
        for j in 1..=n {
            let ta = t + tau * ((j - 1) as f64 / n as f64);
            let tb = if j == n { t + tau } else { t + tau * (j as f64 / n as f64) };
            self.obs.step(ta, tb, &state);
        }
        q0 + area * tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bounce cascade's accumulation, exactly: undamped (zeta = 0) and frictionless (g4 = 0),
    /// after a 6 ms pulse the needle rests on the lift stop; it drops as X = X_p + (1 - X_p) cos t
    /// to the seat (speed v1 = (1 - X_p) sin T0 at cos T0 = -X_p / (1 - X_p)), and every rebound at
    /// speed v flies X = X_p (1 - cos t) + v sin t for T = 2 atan(v / |X_p|) and comes back at the
    /// same speed (energy is conserved), with integral X_p (T - sin T) + v (1 - cos T). The
    /// cascade rebounds at e v_n while that is above `REST_SPEED`, then rests with its remaining
    /// flights summed in closed form.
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
        // The rebound below REST_SPEED rests, the rest of its cascade summed under the force at the
        // seat (`Cascade`, a = -X_p up and down, r = e): excursion w^3 c / (3 a) / (1 - r^3), c = 2 / a.
        let (w, a) = (e * v, -xp);
        total += 2.0 * w.powi(3) / (3.0 * a * a * (1.0 - e.powi(3)));
        let expected = q_open_mg + d.mass_scale(p) * 1e6 * total;
        let closing: Vec<&str> = inj.events[k0 + 1..].iter().map(|e| e.label).collect();
        assert_eq!(closing.iter().filter(|l| **l == "impact_seat").count(), impacts);
        assert_eq!(closing.last(), Some(&"rest_seat"));
        assert!((inj.mass_mg - expected).abs() < 1e-12 * expected, "{} vs {expected}", inj.mass_mg);
    }
}

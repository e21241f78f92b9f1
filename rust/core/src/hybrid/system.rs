//! What a hybrid system declares to the solver.
//!
//! A system has a continuous state `y` (a fixed-size vector) and a discrete mode that it keeps
//! itself (free flight / resting / stuck, magnetization branch, supply on / off). The solver sees
//! only four things: the right-hand side in the current mode, the event functions active in the
//! current mode, the reset that each event applies, and the next scheduled time event. This is the
//! whole interface; a new model implements this trait and gets every integrator, exact event
//! location, the Zeno guard and the sweeps.

use nalgebra::SVector;

/// The continuous state of a system with `N` components.
pub type State<const N: usize> = SVector<f64, N>;

/// Which sign changes of an event function count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// from g > 0 to g <= 0
    Falling,
    /// from g < 0 to g >= 0
    Rising,
    /// either
    Either,
}

impl Direction {
    /// Does going from `g0` to `g1` count as a crossing in this direction?
    /// `g0` must be off zero (the event layer deactivates functions sitting at zero).
    #[inline]
    pub fn crosses(self, g0: f64, g1: f64) -> bool {
        match self {
            Direction::Falling => g0 > 0.0 && g1 <= 0.0,
            Direction::Rising => g0 < 0.0 && g1 >= 0.0,
            Direction::Either => (g0 > 0.0 && g1 <= 0.0) || (g0 < 0.0 && g1 >= 0.0),
        }
    }
}

/// What the driver tells a reset about the integration, so that rest rules can adapt to the
/// method (docs/numerics.md: explicit Euler needs a rest rule tied to its step).
#[derive(Clone, Copy, Debug)]
pub struct EventCtx {
    /// The fixed step of a fixed-step method; `None` for the adaptive DOPRI5 and RODAS.
    pub fixed_step: Option<f64>,
    /// The time resolution of event location at this instant: two events closer than this
    /// cannot be told apart; [`crate::hybrid::contact::INSTANT_RESOLUTIONS`] of it make one
    /// instant of the Zeno guard (a flight shorter than that is a Zeno cascade's tail).
    pub time_resolution: f64,
    /// The method is first order (explicit Euler): a fixed step drifts the energy of a flight by
    /// O(h), which a cascade's rest rule must outrun (docs/numerics.md, "Contact mechanics").
    pub first_order: bool,
}

impl EventCtx {
    /// The context of an exact (closed-form) driver at time resolution `time_resolution`.
    pub fn exact(time_resolution: f64) -> Self {
        EventCtx { fixed_step: None, time_resolution, first_order: false }
    }
}

/// What happened at an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventOutcome {
    /// A short name for the event log ("impact_seat", "rest_seat", "pulse_end", ...).
    pub label: &'static str,
    /// Stop the integration here (e.g. the needle rests closed after the pulse).
    pub stop: bool,
    /// Neither the state nor the mode changed (a checkpoint that only takes a copy): the
    /// right-hand side is the same function on both sides, so the solver continues without a
    /// restart (its last stage and its step-size proposal stay valid).
    pub unchanged: bool,
}

impl EventOutcome {
    pub fn go(label: &'static str) -> Self {
        EventOutcome { label, stop: false, unchanged: false }
    }
    pub fn stop(label: &'static str) -> Self {
        EventOutcome { label, stop: true, unchanged: false }
    }
    /// An event that changed nothing (see [`EventOutcome::unchanged`]).
    pub fn unchanged(label: &'static str) -> Self {
        EventOutcome { label, stop: false, unchanged: true }
    }
}

/// A hybrid dynamical system y' = f(t, y; mode) with state events and time events.
pub trait System<const N: usize> {
    /// The right-hand side in the current mode.
    fn rhs(&self, t: f64, y: &State<N>) -> State<N>;

    /// The largest decay rate of the system's linear parts (1 / its shortest time constant, in
    /// its own time unit), where the model knows it: a fixed step beyond the method's stability
    /// limit on that rate is refused before the run (docs/numerics.md, "Fixed steps"). None:
    /// not known (then only a state the steps blow up tells).
    fn fastest_rate(&self) -> Option<f64> {
        None
    }

    /// How many event functions are active in the current mode.
    fn n_events(&self) -> usize {
        0
    }

    /// Event function `k` (0 <= k < n_events) and the direction in which its zero counts.
    fn event(&self, _k: usize, _t: f64, _y: &State<N>) -> (f64, Direction) {
        (1.0, Direction::Either)
    }

    /// Apply the reset of event `k` at time `t`: may change `y` and the mode.
    fn apply_event(&mut self, _k: usize, _t: f64, _y: &mut State<N>, _ctx: &EventCtx) -> EventOutcome {
        EventOutcome::go("none")
    }

    /// The next scheduled time event strictly after `t` (the end of an electrical pulse, a
    /// breakpoint of a voltage waveform). Steps are shortened to land on it exactly.
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Apply the time event that is due at `t`.
    fn apply_time_event(&mut self, _t: f64, _y: &mut State<N>, _ctx: &EventCtx) -> EventOutcome {
        EventOutcome::go("time")
    }
}

/// Receives the integration as it happens: every accepted (possibly event-shortened) step with its
/// interpolant, and every event. Dense sampling at user times is done here, from the interpolant.
pub trait Observer<const N: usize> {
    /// An accepted step on `[t0, t1]`; `dense(t)` is the step's interpolant for t in [t0, t1].
    fn step(&mut self, _t0: f64, _t1: f64, _dense: &dyn Fn(f64) -> State<N>) {}
    /// An event at `t` with the state before and after its reset.
    fn event(&mut self, _t: f64, _label: &'static str, _before: &State<N>, _after: &State<N>) {}
    /// Does this observer look at steps at all? A driver that produces steps only for its
    /// observer (the gas injector's closed-form closing phase) skips that work when it does not.
    fn wants_steps(&self) -> bool {
        true
    }
}

/// An observer that records nothing.
pub struct NoObserver;
impl<const N: usize> Observer<N> for NoObserver {
    fn wants_steps(&self) -> bool {
        false
    }
}

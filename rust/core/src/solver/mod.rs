//! The integrators behind one interface, and the driver loop that joins them to the event layer.
//!
//! A [`Stepper`] knows how to take one accepted step from (t, y) and to interpolate inside it;
//! [`integrate`] owns everything else: time events, state events (sampled on the interpolant,
//! located by the root finder in [`crate::events`]), resets, clean restarts, counters, the Zeno
//! guard. Adding an integrator means adding one `Stepper` and one `Method` variant.

pub mod dopri5;
pub mod fixed;

use crate::error::SolveError;
use crate::system::{Observer, State, System};

/// Which integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Explicit Euler, fixed step `dt`.
    Euler { dt: f64 },
    /// Classical fourth-order Runge-Kutta, fixed step `dt`.
    Rk4 { dt: f64 },
    /// Dormand-Prince 5(4) with Hairer's step control and dense output.
    Dopri5 { rtol: f64, atol: f64 },
}

/// Options shared by all integrators.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Interior points of every step's interpolant where event functions are sampled (besides
    /// the step ends), so that two crossings inside one step are not missed.
    pub event_samples: usize,
    /// Relative time tolerance of event location (times the time scale of the run).
    pub event_tol: f64,
    /// Events within `event_tol` of each other that count as one instant for the Zeno guard.
    pub max_events_per_instant: usize,
    /// Upper bound on accepted steps.
    pub max_steps: usize,
    /// Largest step (adaptive) ; `f64::INFINITY` for none.
    pub h_max: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { event_samples: 4, event_tol: 1e-12, max_events_per_instant: 64, max_steps: 10_000_000, h_max: f64::INFINITY }
    }
}

/// Work counters of one integration (spec/numerics.md: nfcn, nstep, naccpt, nrejct).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub n_rhs: usize,
    pub n_steps: usize,
    pub n_accepted: usize,
    pub n_rejected: usize,
    pub n_events: usize,
}

/// The end of an integration.
#[derive(Clone, Copy, Debug)]
pub struct Solution<const N: usize> {
    pub t: f64,
    pub y: State<N>,
    /// The integration was ended by an event (not by reaching `t_end`).
    pub stopped_by_event: bool,
    pub stats: Stats,
}

impl Method {
    /// Check the method's own numbers; the message says what is allowed.
    pub fn validate(&self) -> Result<(), SolveError> {
        todo!()
    }
}

/// Integrate `sys` from (t0, y0) to `t_end` (or until an event says stop).
pub fn integrate<const N: usize, S: System<N>, O: Observer<N>>(
    sys: &mut S,
    t0: f64,
    y0: State<N>,
    t_end: f64,
    method: Method,
    opts: &Options,
    obs: &mut O,
) -> Result<Solution<N>, SolveError> {
    let _ = (sys, t0, y0, t_end, method, opts, obs);
    todo!()
}

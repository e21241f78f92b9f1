//! The integrators behind one interface, and the driver loop that joins them to the event layer.
//!
//! A [`Stepper`] knows how to take one accepted step from (t, y) and to interpolate inside it;
//! [`integrate`] owns everything else: time events, state events (sampled on the interpolant,
//! located by the root finder in [`crate::hybrid::events`]), resets, clean restarts, counters, the Zeno
//! guard. Adding an integrator means adding one `Stepper` and one `Method` variant.

mod adaptive;
pub mod dopri5;
pub mod fixed;
pub mod rodas;

use crate::error::{check_positive, check_range, short, SolveError, TimeUnit};
use crate::hybrid::contact::INSTANT_RESOLUTIONS;
use crate::hybrid::events::{locate, EventMemory};
use crate::hybrid::system::{Direction, EventCtx, Observer, State, System};
use dopri5::Dopri5;
use fixed::{FixedKind, FixedStep};
use rodas::Rodas;

/// Which integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Explicit Euler, fixed step `dt`.
    Euler { dt: f64 },
    /// Classical fourth-order Runge-Kutta, fixed step `dt`.
    Rk4 { dt: f64 },
    /// Dormand-Prince 5(4) with Hairer's step control and dense output.
    Dopri5 { rtol: f64, atol: f64 },
    /// RODAS, Hairer & Wanner's L-stable Rosenbrock method of order 4(3) with dense output, for
    /// stiff problems; the same `rtol` / `atol` meaning and limits as DOPRI5.
    Rodas { rtol: f64, atol: f64 },
}

/// Options shared by all integrators.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Interior points of every step's interpolant where event functions are sampled (besides
    /// the step ends), so that two crossings inside one step are not missed.
    pub event_samples: usize,
    /// Relative time tolerance of event location (times the time scale of the run).
    pub event_tol: f64,
    /// The Zeno guard: more events than this within one instant (each within
    /// [`INSTANT_RESOLUTIONS`] event resolutions of the one before) is an error.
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

/// The cap on adaptive steps of one run inside a prediction of measured data (a fit, a
/// diagnosis): a shot or a pulse takes hundreds of steps, so a parameter set that needs this many
/// is far from physical, and failing it at once keeps a fit from stalling for minutes on it.
pub const PREDICTION_MAX_ADAPTIVE_STEPS: usize = 200_000;

impl Options {
    /// Default options for one run of a prediction with `method`: adaptive runs capped at
    /// [`PREDICTION_MAX_ADAPTIVE_STEPS`] steps (fixed steps keep the default: their count is the
    /// caller's choice of step).
    pub fn for_prediction(method: Method) -> Options {
        match method {
            Method::Dopri5 { .. } | Method::Rodas { .. } => Options { max_steps: PREDICTION_MAX_ADAPTIVE_STEPS, ..Options::default() },
            _ => Options::default(),
        }
    }
}

/// Work counters of one integration (docs/numerics.md: nfcn, nstep, naccpt, nrejct, and for
/// RODAS njac, ndec). `n_rhs` counts every evaluation of f, those of finite-difference
/// Jacobians included.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub n_rhs: usize,
    pub n_steps: usize,
    pub n_accepted: usize,
    pub n_rejected: usize,
    pub n_events: usize,
    /// Jacobian evaluations (RODAS; zero for the explicit methods).
    pub n_jac: usize,
    /// LU decompositions (RODAS; zero for the explicit methods).
    pub n_lu: usize,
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
    /// The integrator names a user may give (`"rk45"` is accepted for `"dopri5"`).
    pub const NAMES: [&'static str; 4] = ["dopri5", "rodas", "rk4", "euler"];
    /// Allowed relative tolerance of DOPRI5 and RODAS, the same for every model.
    pub const RTOL_RANGE: (f64, f64) = (1e-14, 0.1);
    /// Allowed absolute tolerance of DOPRI5 and RODAS, in the model's own (scaled) state units.
    pub const ATOL_RANGE: (f64, f64) = (1e-300, 1.0);
    /// Allowed fixed step of RK4 and Euler at a model's edge, in milliseconds.
    pub const DT_MS_RANGE: (f64, f64) = (1e-9, 1.0);

    /// The method called `name` (case-insensitive, see [`Method::NAMES`]) with these numbers;
    /// `dt` is in whatever time unit the caller means (see [`Method::in_time_unit`]).
    pub fn from_name(name: &str, rtol: f64, atol: f64, dt: f64) -> Result<Method, SolveError> {
        match name.to_ascii_lowercase().as_str() {
            "dopri5" | "rk45" => Ok(Method::Dopri5 { rtol, atol }),
            "rodas" => Ok(Method::Rodas { rtol, atol }),
            "rk4" => Ok(Method::Rk4 { dt }),
            "euler" => Ok(Method::Euler { dt }),
            other => Err(SolveError::InvalidInput(format!(
                "unknown integrator {other:?}; allowed: {}",
                Method::NAMES.map(|n| format!("'{n}'")).join(", ")
            ))),
        }
    }

    /// Check the method's own numbers; the message says what is allowed.
    pub fn validate(&self) -> Result<(), SolveError> {
        match *self {
            Method::Euler { dt } | Method::Rk4 { dt } => check_positive("dt (fixed step)", dt).map(|_| ()),
            Method::Dopri5 { rtol, atol } | Method::Rodas { rtol, atol } => {
                check_range("rtol", rtol, 1e-14, 1.0)?;
                check_range("atol", atol, 0.0, f64::MAX)?;
                Ok(())
            }
        }
    }

    /// Check a method given at a model's edge (fixed steps in ms) against the limits that hold
    /// for every model: [`Method::RTOL_RANGE`], [`Method::ATOL_RANGE`], [`Method::DT_MS_RANGE`].
    pub fn check_limits(&self) -> Result<(), SolveError> {
        match *self {
            Method::Dopri5 { rtol, atol } | Method::Rodas { rtol, atol } => {
                check_range("rtol", rtol, Method::RTOL_RANGE.0, Method::RTOL_RANGE.1)?;
                check_range("atol", atol, Method::ATOL_RANGE.0, Method::ATOL_RANGE.1)?;
            }
            Method::Euler { dt } | Method::Rk4 { dt } => {
                check_range("dt_ms", dt, Method::DT_MS_RANGE.0, Method::DT_MS_RANGE.1)?;
            }
        }
        Ok(())
    }

    /// The same method with its fixed step converted from ms to a model's time unit
    /// (`units_per_ms` model time units per millisecond); tolerances are unchanged.
    pub fn in_time_unit(self, units_per_ms: f64) -> Method {
        match self {
            Method::Euler { dt } => Method::Euler { dt: dt * units_per_ms },
            Method::Rk4 { dt } => Method::Rk4 { dt: dt * units_per_ms },
            m @ (Method::Dopri5 { .. } | Method::Rodas { .. }) => m,
        }
    }

    /// The fixed step of a fixed-step method.
    pub fn fixed_step(&self) -> Option<f64> {
        match *self {
            Method::Euler { dt } | Method::Rk4 { dt } => Some(dt),
            Method::Dopri5 { .. } | Method::Rodas { .. } => None,
        }
    }
}

/// One integrator: takes accepted steps and interpolates inside the last one.
pub trait Stepper<const N: usize> {
    /// (Re)start at (t, y): evaluate f afresh and choose a first step (no reuse of stages across
    /// a discontinuity). `span` bounds the first step.
    fn restart<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, span: f64);
    /// Take one accepted step from (t, y) that ends at or before `t_limit` (exactly at it when
    /// the step would pass it). Rejected attempts are retried internally.
    fn step<S: System<N>>(&mut self, sys: &S, t: f64, y: &State<N>, t_limit: f64) -> Result<(f64, State<N>), SolveError>;
    /// The interpolant of the last accepted step.
    fn dense(&self, t: f64) -> State<N>;
    /// f at the current point (the end of the last accepted step, or the restart point).
    fn derivative(&self) -> &State<N>;
    fn stats(&self) -> Stats;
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
    method.validate()?;
    if !t0.is_finite() || t_end.is_nan() || t_end < t0 {
        return Err(SolveError::InvalidInput(format!("time span [{}, {}] must be finite and increasing", short(t0), short(t_end))));
    }
    if !y0.iter().all(|v| v.is_finite()) {
        return Err(SolveError::InvalidInput("initial state contains NaN or infinity".into()));
    }
    if let (Some(dt), Some(rate)) = (method.fixed_step(), sys.fastest_rate()) {
        // The stability limits of the explicit methods on a real decay y' = -rate y: Euler
        // |1 - z| <= 1 (z <= 2), RK4 its quartic (z <= 2.785). Beyond them the state grows step
        // by step, into nonsense long before it overflows.
        let limit = if matches!(method, Method::Euler { .. }) { 2.0 } else { 2.785 };
        if dt * rate > limit {
            return Err(SolveError::UnstableStep { t: t0, h: dt, unit: TimeUnit::Model });
        }
    }
    match method {
        Method::Euler { dt } => run(sys, t0, y0, t_end, &mut FixedStep::new(FixedKind::Euler, dt, t0), method, opts, obs),
        Method::Rk4 { dt } => run(sys, t0, y0, t_end, &mut FixedStep::new(FixedKind::Rk4, dt, t0), method, opts, obs),
        Method::Dopri5 { rtol, atol } => run(sys, t0, y0, t_end, &mut Dopri5::new(rtol, atol, opts.h_max), method, opts, obs),
        Method::Rodas { rtol, atol } => run(sys, t0, y0, t_end, &mut Rodas::new(rtol, atol, opts.h_max), method, opts, obs),
    }
}

/// The driver loop shared by all steppers: step, look for events on the step's interpolant,
/// cut the step at the earliest one, reset, restart; land exactly on time events.
#[allow(clippy::too_many_arguments)]
fn run<const N: usize, S: System<N>, O: Observer<N>, St: Stepper<N>>(
    sys: &mut S,
    t0: f64,
    y0: State<N>,
    t_end: f64,
    stepper: &mut St,
    method: Method,
    opts: &Options,
    obs: &mut O,
) -> Result<Solution<N>, SolveError> {
    let mut d = Driver {
        ctx: EventCtx { fixed_step: method.fixed_step(), time_resolution: 0.0, first_order: matches!(method, Method::Euler { .. }) },
        opts: *opts,
        clock: EventClock::new(opts, t0, t_end),
        memory: EventMemory::default(),
    };
    let mut t = t0;
    let mut y = y0;
    let mut samples: Vec<f64> = Vec::with_capacity(opts.event_samples + 1);

    // At the start no event has fired: functions at zero are judged by their direction of travel
    // (an event due at t0 itself, e.g. a body starting on a stop while moving into it, fires now).
    stepper.restart(sys, t, &y, t_end - t);
    if d.settle(sys, t, &mut y, None, stepper, obs)? {
        return Ok(d.finish(t, y, true, stepper));
    }

    let mut steps = 0usize;
    while t < t_end {
        steps += 1;
        if steps > opts.max_steps {
            return Err(SolveError::TooManySteps { t, steps: opts.max_steps, unit: TimeUnit::Model });
        }
        let time_event = sys.next_time_event(t).filter(|&te| te > t && te <= t_end);
        let t_limit = time_event.unwrap_or(t_end);
        let (t1, y1) = stepper.step(sys, t, &y, t_limit)?;

        // Sample every active event function at interior points of the interpolant and at the
        // step end; at the first sub-interval where any crosses, locate each crossing there and
        // keep the earliest.
        let n_ev = sys.n_events();
        let mut hit: Option<(usize, f64)> = None;
        if n_ev > 0 {
            let sample_times: &[f64] = if opts.event_samples == 0 {
                std::slice::from_ref(&t1)
            } else {
                samples.clear();
                for j in 1..=opts.event_samples {
                    samples.push(t + (t1 - t) * (j as f64) / (opts.event_samples as f64 + 1.0));
                }
                samples.push(t1);
                &samples
            };
            let mut ta = t;
            for &tb in sample_times {
                let yb = if tb == t1 { y1 } else { stepper.dense(tb) };
                for k in 0..n_ev {
                    let (gb, dir) = sys.event(k, tb, &yb);
                    if !gb.is_finite() {
                        return Err(SolveError::NonFinite { t: tb, unit: TimeUnit::Model });
                    }
                    if let Some(ga) = d.memory.sample(k, dir, gb) {
                        let tol = opts.event_tol * d.time_scale(tb);
                        let g = |s: f64| sys.event(k, s, &stepper.dense(s)).0;
                        let root = locate(g, dir, ta, ga, tb, gb, tol);
                        if hit.is_none_or(|(_, tr)| root < tr) {
                            hit = Some((k, root));
                        }
                    }
                }
                if hit.is_some() {
                    break;
                }
                ta = tb;
            }
        }

        if let Some((k, te)) = hit {
            obs.step(t, te, &|s| stepper.dense(s));
            t = te;
            y = if te == t1 { y1 } else { stepper.dense(te) };
            let g_root = sys.event(k, t, &y).0;
            if d.settle(sys, t, &mut y, Some((k, g_root)), stepper, obs)? {
                return Ok(d.finish(t, y, true, stepper));
            }
            continue;
        }

        obs.step(t, t1, &|s| stepper.dense(s));
        t = t1;
        y = y1;
        if time_event == Some(t) {
            let before = y;
            d.ctx.time_resolution = opts.event_tol * d.time_scale(t);
            let out = sys.apply_time_event(t, &mut y, &d.ctx);
            d.count_event(t)?;
            obs.event(t, out.label, &before, &y);
            if out.stop {
                return Ok(d.finish(t, y, true, stepper));
            }
            if out.unchanged {
                // Nothing was reset (a checkpoint): the right-hand side is the same function on
                // both sides of t, so the last stage (FSAL) is f(t, y) and the step-size proposal
                // is the controller's own (a step clamped onto a time event keeps the longer
                // earlier proposal). The event memory holds this step end's values. Restarting
                // would only cost an evaluation and a HINIT guess (docs/numerics.md, "Events": the restart
                // is needed after a reset, when the stage is stale).
                debug_assert!(y == before);
                continue;
            }
            stepper.restart(sys, t, &y, t_end - t);
            if d.settle(sys, t, &mut y, None, stepper, obs)? {
                return Ok(d.finish(t, y, true, stepper));
            }
        }
    }
    Ok(d.finish(t, y, false, stepper))
}

/// The event bookkeeping of one run over [t0, t_end], shared by every driver of a hybrid system
/// (the integrator loop here, and closed-form drivers such as the gas injector's closing phase,
/// which must apply the same rules): the time scale of the event tolerances, the event count and
/// the Zeno guard.
#[derive(Clone, Copy, Debug)]
pub struct EventClock {
    event_tol: f64,
    max_events_per_instant: usize,
    t0: f64,
    t_end: f64,
    n_events: usize,
    last_event_t: f64,
    same_instant: usize,
}

impl EventClock {
    pub fn new(opts: &Options, t0: f64, t_end: f64) -> Self {
        EventClock {
            event_tol: opts.event_tol,
            max_events_per_instant: opts.max_events_per_instant,
            t0,
            t_end,
            n_events: 0,
            last_event_t: f64::NEG_INFINITY,
            same_instant: 0,
        }
    }

    /// The time scale against which event tolerances are relative.
    #[inline]
    pub fn time_scale(&self, t: f64) -> f64 {
        t.abs().max((self.t_end - self.t0).abs().min(1e300)).max(1e-300)
    }

    /// The time resolution of event location at `t` ([`EventCtx::time_resolution`]).
    #[inline]
    pub fn time_resolution(&self, t: f64) -> f64 {
        self.event_tol * self.time_scale(t)
    }

    /// Count one event and run the Zeno guard: too many events at one instant is an error.
    pub fn count(&mut self, t: f64) -> Result<(), SolveError> {
        self.n_events += 1;
        if t - self.last_event_t <= INSTANT_RESOLUTIONS * self.time_resolution(t) {
            self.same_instant += 1;
            if self.same_instant > self.max_events_per_instant {
                return Err(SolveError::Zeno { t, count: self.same_instant, unit: TimeUnit::Model });
            }
        } else {
            self.same_instant = 1;
        }
        self.last_event_t = t;
        Ok(())
    }

    pub fn n_events(&self) -> usize {
        self.n_events
    }
}

/// The driver's bookkeeping between steps: event memory, counters and the Zeno guard.
struct Driver {
    ctx: EventCtx,
    opts: Options,
    clock: EventClock,
    memory: EventMemory,
}

impl Driver {
    /// The time scale against which event tolerances are relative.
    fn time_scale(&self, t: f64) -> f64 {
        self.clock.time_scale(t)
    }

    /// Count one event and run the Zeno guard: too many events at one instant is an error.
    fn count_event(&mut self, t: f64) -> Result<(), SolveError> {
        self.clock.count(t)
    }

    fn finish<const N: usize, St: Stepper<N>>(&self, t: f64, y: State<N>, stopped: bool, stepper: &St) -> Solution<N> {
        let mut stats = stepper.stats();
        stats.n_events = self.clock.n_events();
        Solution { t, y, stopped_by_event: stopped, stats }
    }

    /// Apply the reset of a fired event (`fired`: its index and its value at the root), restart
    /// the stepper and re-arm the event functions; repeat while an event is due at this same
    /// instant (a reset can make another one due). Returns true when an event said stop.
    ///
    fn settle<const N: usize, S: System<N>, St: Stepper<N>, O: Observer<N>>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut State<N>,
        mut fired: Option<(usize, f64)>,
        stepper: &mut St,
        obs: &mut O,
    ) -> Result<bool, SolveError> {
        loop {
            if let Some((k, _)) = fired {
                let before = *y;
                self.ctx.time_resolution = self.opts.event_tol * self.time_scale(t);
                let out = sys.apply_event(k, t, y, &self.ctx);
                self.count_event(t)?;
                obs.event(t, out.label, &before, y);
                if out.stop {
                    return Ok(true);
                }
                stepper.restart(sys, t, y, self.clock.t_end - t);
            }
            let due = arm_events(sys, t, y, stepper.derivative(), fired, self.time_scale(t), &mut self.memory);
            match due {
                Some(k) => fired = Some((k, 0.0)),
                None => return Ok(false),
            }
        }
    }
}

/// A tiny look ahead along f from (t, y), to judge the direction of travel of a function at zero.
fn probe_step(scale: f64) -> f64 {
    1e-9 * scale
}

/// Arm every event function of the current mode at (t, y) (docs/numerics.md, re-triggering).
///
/// A function off zero is armed with its value as reference. A function at zero (exactly, or for
/// the function that just fired: within `fired_band`, since its root was taken on the
/// pre-crossing side) is judged by its direction of travel along f:
/// - moving through zero in its own direction: due now (returned) — unless it is the function
///   that just fired, which is then merely continuing through the same crossing and waits until
///   it is clearly off zero;
/// - moving back to its pre-crossing side (a reversed body leaving a stop): armed at once with a
///   virtual pre-crossing reference, so a return within the first step is not missed;
/// - not moving: waits until it moves off zero.
fn arm_events<const N: usize, S: System<N>>(
    sys: &S,
    t: f64,
    y: &State<N>,
    f: &State<N>,
    fired: Option<(usize, f64)>,
    scale: f64,
    memory: &mut EventMemory,
) -> Option<usize> {
    memory.clear();
    let dt = probe_step(scale);
    let y_probe = y + f * dt;
    let mut due = None;
    for k in 0..sys.n_events() {
        let (g, dir) = sys.event(k, t, y);
        let is_fired = fired.is_some_and(|(kf, _)| kf == k);
        let band = match fired {
            Some((kf, g_root)) if kf == k => 2.0 * g_root.abs(),
            _ => 0.0,
        };
        memory.push(g, band);
        if g.abs() > band {
            continue;
        }
        let (gp, _) = sys.event(k, t + dt, &y_probe);
        let (through, back) = match dir {
            Direction::Falling => (gp < 0.0, gp > 0.0),
            Direction::Rising => (gp > 0.0, gp < 0.0),
            Direction::Either => (false, false),
        };
        if through && !is_fired && due.is_none() {
            due = Some(k);
        } else if back {
            memory.reference[k] = Some(if gp > 0.0 { f64::MIN_POSITIVE } else { -f64::MIN_POSITIVE });
        }
    }
    due
}

//! Runs of the gas injector: one injection (trajectory + event log), the injected mass of one
//! pulse, the injected-mass chart over pulse lengths, and 2-D sweeps.
//!
//! The chart integrates the opening phase ONCE, to the longest pulse end, with every pulse end as
//! a time event where the system (mode and state) is cloned; each closing phase then starts from
//! its clone. Closing phases run in parallel with rayon; each is an independent deterministic
//! computation, so the parallel chart equals the serial one bit for bit.
//!
//! The closing phase runs in closed form ([`super::closing`]) where the model has one and
//! [`RunConfig::closing`] asks for it (the default [`Closing::Auto`]: for DOPRI5 and RK4, not for
//! the paper's Euler); otherwise it is integrated with the run's method.
//!
//! Written once for any [`PulsedInjector`], so the dimensionless model and the SI model
//! ([`super::si`]) share the procedure and must give the same chart.

use super::effects::GasEffects;
use super::model::GasInjector;
use super::output::{EventRecord, Injection, Sample, Trajectory};
use crate::hybrid::record::Recorder;
use super::params::DimensionlessParams;
use crate::error::{check_range, SolveError, TimeUnit};
use crate::solver::{integrate, Method, Options, Solution};
use crate::hybrid::system::{EventCtx, EventOutcome, NoObserver, Observer, State, System};
use rayon::prelude::*;

/// A pulse-driven injector the chart procedure can run.
pub trait PulsedInjector<const N: usize>: System<N> + Clone + Send + Sync {
    /// Model time units per millisecond.
    fn time_per_ms(&self) -> f64;
    /// The state before the pulse (needle on the seat, no current).
    fn initial_state(&self) -> State<N>;
    /// Schedule the pulse end at model time `t` (`f64::INFINITY`: supply on for good).
    fn set_pulse_end(&mut self, t: f64);
    /// Apply the pulse-end reset at `t` now (stops when the needle rests closed).
    /// (`System::apply_time_event` must be a no-op labelled "time" when no time event is due.)
    fn end_pulse(&mut self, t: f64, y: &mut State<N>) -> EventOutcome;
    /// The injected mass so far [kg].
    fn mass_kg(&self, y: &State<N>) -> f64;
    /// One point in SI.
    fn sample(&self, t: f64, y: &State<N>) -> Sample;
    /// Has the needle left the seat?
    fn opened(&self) -> bool;
    /// p / p_amb of the run and the gas's critical ratio (for the `choked` flag).
    fn choked(&self) -> bool;
    /// The closing phase from the pulse end at `t` (reset applied) until the needle rests on the
    /// seat or `t_end`, in closed form, if the model has one for its current configuration;
    /// None: the caller integrates it with `method`.
    fn close_exact<O: Observer<N>>(
        &mut self,
        _t: f64,
        _y: &State<N>,
        _t_end: f64,
        _method: Method,
        _opts: &Options,
        _obs: &mut O,
    ) -> Option<Result<Solution<N>, SolveError>> {
        None
    }
}

impl PulsedInjector<6> for GasInjector {
    fn time_per_ms(&self) -> f64 {
        self.theta_per_ms()
    }
    fn initial_state(&self) -> State<6> {
        GasInjector::initial_state(self)
    }
    fn set_pulse_end(&mut self, t: f64) {
        GasInjector::set_pulse_end(self, t)
    }
    fn end_pulse(&mut self, t: f64, y: &mut State<6>) -> EventOutcome {
        GasInjector::end_pulse(self, t, y)
    }
    fn mass_kg(&self, y: &State<6>) -> f64 {
        GasInjector::mass_kg(self, y)
    }
    fn sample(&self, t: f64, y: &State<6>) -> Sample {
        GasInjector::sample(self, t, y)
    }
    fn opened(&self) -> bool {
        self.mode().left_seat
    }
    fn choked(&self) -> bool {
        let c = &self.params().conditions;
        self.pressure() / c.ambient_pressure >= c.gas.critical_pressure_ratio()
    }
    fn close_exact<O: Observer<6>>(
        &mut self,
        t: f64,
        y: &State<6>,
        t_end: f64,
        method: Method,
        opts: &Options,
        obs: &mut O,
    ) -> Option<Result<Solution<6>, SolveError>> {
        super::closing::close(self, t, y, t_end, method, opts, obs)
    }
}

/// The paper's integrator: explicit Euler at a fixed 1/3200 ms (the step in ms, as in every
/// [`RunConfig`]).
pub const PAPER_EULER: Method = Method::Euler { dt: 1.0 / 3200.0 };

/// How the closing phase (after the pulse end) is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Closing {
    /// [`Closing::Analytic`] for DOPRI5 and RK4, [`Closing::Numerical`] for explicit Euler.
    ///
    /// Euler keeps its numerical closing phase: that is the paper's procedure (the paper's chart
    /// is Euler throughout), and it is the more accurate chart. Euler lags the needle's motion by
    /// about half a step in both phases, and in the long-pulse (linear) zone the two lags cancel
    /// in the mass: at 1/3200 ms the all-Euler chart is 4.7e-4 mg off, Euler with the exact
    /// closing 5.0e-3 mg (both first order; the bounce zone is ~0.1 mg off either way).
    #[default]
    Auto,
    /// In closed form ([`super::closing`]) wherever the model's closing phase is linear (for the
    /// gas injector: a constant force, or the decaying coil force of `eddy_current_lag` and
    /// `current_decay`, alone or together; not with `rail_pressure_drop`, user-defined terms, or
    /// `gap_dependent_force` together with a decaying force), whatever the integrator of the
    /// opening phase; numerically elsewhere (the module docs of [`super::closing`] list the
    /// cases). The closed form is exact, and its rest rule is the exact one (rebound slower than
    /// `REST_SPEED`): a fixed-step method's rest rule does not apply there.
    Analytic,
    /// Integrated with the run's method, like the opening phase.
    Numerical,
}

impl Closing {
    pub const NAMES: [&'static str; 3] = ["auto", "analytic", "numerical"];

    pub fn from_name(name: &str) -> Result<Closing, SolveError> {
        match name.to_ascii_lowercase().as_str() {
            "auto" => Ok(Closing::Auto),
            "analytic" => Ok(Closing::Analytic),
            "numerical" => Ok(Closing::Numerical),
            other => Err(SolveError::InvalidInput(format!(
                "closing = {other:?}; allowed: {}",
                Closing::NAMES.map(|n| format!("'{n}'")).join(", ")
            ))),
        }
    }

    /// Does this choice ask for the closed form with `method`?
    pub fn analytic_with(self, method: &Method) -> bool {
        match self {
            Closing::Auto => !matches!(method, Method::Euler { .. }),
            Closing::Analytic => true,
            Closing::Numerical => false,
        }
    }
}

/// How to run: integrator, solver options, the closing phase, and how long it may last.
#[derive(Clone, Copy, Debug)]
pub struct RunConfig {
    /// The integrator; fixed steps in ms (converted to model time per model).
    pub method: Method,
    pub options: Options,
    /// The needle must rest closed within this time after the pulse end [ms], else the run is
    /// an error (it would otherwise never end, e.g. xi = 1 without damping and friction).
    pub closing_horizon_ms: f64,
    /// Closed form or integration after the pulse end (default [`Closing::Auto`]).
    pub closing: Closing,
}

impl Default for RunConfig {
    /// DOPRI5 with rtol = atol = 1e-8 (the state is O(1) by construction), 100 ms horizon,
    /// closed-form closing phase where it applies ([`Closing::Auto`]).
    fn default() -> Self {
        RunConfig {
            method: Method::Dopri5 { rtol: 1e-8, atol: 1e-8 },
            options: Options::default(),
            closing_horizon_ms: 100.0,
            closing: Closing::Auto,
        }
    }
}

impl RunConfig {
    /// Default options for `method` (fixed steps in ms). Euler's interpolant is linear, and every event function
    /// of this model is monotone along a straight line in state space (X, 1 - X, s X', I - I_g, the
    /// release margins as monotone functions of I), so sampling interior points of an Euler step
    /// cannot find a crossing its end does not: `event_samples = 0` there (a 5x saving).
    pub fn with_method(method: Method) -> Self {
        let mut options = Options::default();
        if let Method::Euler { .. } = method {
            options.event_samples = 0;
        }
        RunConfig { method, options, ..RunConfig::default() }
    }

    /// Is the closing phase to be computed in closed form (where the model has one)?
    pub fn analytic_closing(&self) -> bool {
        self.closing.analytic_with(&self.method)
    }

    /// The method in the model's time unit.
    pub fn method_in(&self, time_per_ms: f64) -> Method {
        self.method.in_time_unit(time_per_ms)
    }

    pub fn validate(&self) -> Result<(), SolveError> {
        self.method.check_limits()?;
        check_range("closing_horizon_ms", self.closing_horizon_ms, 1e-3, 1e6)?;
        Ok(())
    }
}

fn check_pulse_ms(name: &str, t: f64) -> Result<f64, SolveError> {
    if t.is_finite() && (0.0..=1e4).contains(&t) {
        Ok(t)
    } else {
        Err(SolveError::InvalidInput(format!("{name} = {t} ms is outside the allowed range [0, 10000] ms")))
    }
}

/// An integration failure with its time in ms (the model's time is `tpm` units per ms).
fn in_ms(tpm: f64) -> impl Fn(SolveError) -> SolveError {
    move |e| e.in_time_unit(1.0 / tpm, TimeUnit::Milliseconds)
}

fn horizon_error(horizon_ms: f64) -> SolveError {
    SolveError::InvalidInput(format!(
        "the needle did not come to rest on the seat within closing_horizon_ms = {horizon_ms} ms after the pulse end; raise closing_horizon_ms (the closing bounces may not end, e.g. xi near 1 without damping or friction, or friction g4 holds the needle open because it exceeds the closing force of spring and gas)"
    ))
}

/// Run the closing phase from a system whose pulse ends now at `t`: apply the reset, then
/// [`after_pulse`]. Returns the final time and state.
fn close<const N: usize, S: PulsedInjector<N>, O: Observer<N>>(
    sys: &mut S,
    t: f64,
    mut y: State<N>,
    cfg: &RunConfig,
    method: Method,
    obs: &mut O,
) -> Result<(f64, State<N>, crate::Stats), SolveError> {
    let before = y;
    let out = sys.end_pulse(t, &mut y);
    obs.event(t, out.label, &before, &y);
    if out.stop {
        return Ok((t, y, crate::Stats::default()));
    }
    after_pulse(sys, t, y, cfg, method, obs)
}

/// The closing phase after the pulse-end reset at `t`: the closed form (where it applies and
/// `cfg.closing` asks for it) or the integrator, until the needle rests closed, within the
/// closing horizon.
fn after_pulse<const N: usize, S: PulsedInjector<N>, O: Observer<N>>(
    sys: &mut S,
    t: f64,
    y: State<N>,
    cfg: &RunConfig,
    method: Method,
    obs: &mut O,
) -> Result<(f64, State<N>, crate::Stats), SolveError> {
    let t_end = t + cfg.closing_horizon_ms * sys.time_per_ms();
    let exact = if cfg.analytic_closing() { sys.close_exact(t, &y, t_end, method, &cfg.options, obs) } else { None };
    let sol = match exact {
        Some(sol) => sol?,
        None => integrate(sys, t, y, t_end, method, &cfg.options, obs)?,
    };
    if !sol.stopped_by_event {
        return Err(horizon_error(cfg.closing_horizon_ms));
    }
    Ok((sol.t, sol.y, sol.stats))
}

/// A single pulse's run up to its end: the model, whose pulse-end time event applies the reset
/// and then stops the integration (the closing phase is left to [`after_pulse`]).
struct UntilPulseEnd<'a, const N: usize, S: PulsedInjector<N>> {
    inner: &'a mut S,
    /// The model's own outcome of the pulse-end reset, once applied.
    reached: Option<EventOutcome>,
}

impl<'a, const N: usize, S: PulsedInjector<N>> System<N> for UntilPulseEnd<'a, N, S> {
    #[inline]
    fn rhs(&self, t: f64, y: &State<N>) -> State<N> {
        self.inner.rhs(t, y)
    }
    fn fastest_rate(&self) -> Option<f64> {
        self.inner.fastest_rate()
    }
    #[inline]
    fn n_events(&self) -> usize {
        self.inner.n_events()
    }
    #[inline]
    fn event(&self, k: usize, t: f64, y: &State<N>) -> (f64, crate::hybrid::system::Direction) {
        self.inner.event(k, t, y)
    }
    fn apply_event(&mut self, k: usize, t: f64, y: &mut State<N>, ctx: &EventCtx) -> EventOutcome {
        self.inner.apply_event(k, t, y, ctx)
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        self.inner.next_time_event(t)
    }
    fn apply_time_event(&mut self, t: f64, y: &mut State<N>, ctx: &EventCtx) -> EventOutcome {
        let out = self.inner.apply_time_event(t, y, ctx);
        if out.label == "pulse_end" {
            self.reached = Some(out);
            EventOutcome::stop(out.label)
        } else {
            out
        }
    }
}

/// One pulse of length `t_pulse` > 0 (model time) from the initial state to the rest on the
/// seat. Numerical closing: one integration, the pulse end a time event. Otherwise the
/// same integration stops right after the pulse-end reset (same span, hence the same event
/// tolerances and steps up to there) and [`after_pulse`] takes over.
fn run_pulse<const N: usize, S: PulsedInjector<N>, O: Observer<N>>(
    sys: &mut S,
    t_pulse: f64,
    cfg: &RunConfig,
    method: Method,
    obs: &mut O,
) -> Result<(f64, State<N>, crate::Stats), SolveError> {
    let y0 = sys.initial_state();
    let horizon = t_pulse + cfg.closing_horizon_ms * sys.time_per_ms();
    sys.set_pulse_end(t_pulse);
    if !cfg.analytic_closing() {
        let sol = integrate(sys, 0.0, y0, horizon, method, &cfg.options, obs)?;
        if !sol.stopped_by_event {
            return Err(horizon_error(cfg.closing_horizon_ms));
        }
        return Ok((sol.t, sol.y, sol.stats));
    }
    let mut opening = UntilPulseEnd { inner: &mut *sys, reached: None };
    let open = integrate(&mut opening, 0.0, y0, horizon, method, &cfg.options, obs)?;
    let reached = opening.reached;
    match reached {
        Some(out) if !out.stop => {
            let (t, y, mut stats) = after_pulse(sys, open.t, open.y, cfg, method, obs)?;
            let o = open.stats;
            stats.n_rhs += o.n_rhs;
            stats.n_steps += o.n_steps;
            stats.n_accepted += o.n_accepted;
            stats.n_rejected += o.n_rejected;
            stats.n_events += o.n_events;
            Ok((t, y, stats))
        }
        // Closed for good at the pulse end (it never opened), or stopped before it.
        Some(_) => Ok((open.t, open.y, open.stats)),
        None if open.stopped_by_event => Ok((open.t, open.y, open.stats)),
        None => Err(horizon_error(cfg.closing_horizon_ms)),
    }
}

/// One injection of `injection_time_ms` with a recorded trajectory, optional dense samples at
/// `sample_times_ms` (any order; returned sorted), and the event log.
pub fn simulate<const N: usize, S: PulsedInjector<N>>(
    model: &S,
    injection_time_ms: f64,
    sample_times_ms: &[f64],
    cfg: &RunConfig,
) -> Result<Injection, SolveError> {
    cfg.validate()?;
    check_pulse_ms("injection_time_ms", injection_time_ms)?;
    for (k, &t) in sample_times_ms.iter().enumerate() {
        if !t.is_finite() || t < 0.0 {
            return Err(SolveError::InvalidInput(format!(
                "sample_times_ms[{k}] = {t} is outside the allowed range [0, inf) ms"
            )));
        }
    }
    let tpm = model.time_per_ms();
    let method = cfg.method_in(tpm);
    let mut times: Vec<f64> = sample_times_ms.iter().map(|t| t * tpm).collect();
    times.sort_by(f64::total_cmp);
    let mut rec = Recorder::<N>::new(true, times.clone());
    let mut sys = model.clone();
    let t_pulse = injection_time_ms * tpm;
    let y0 = sys.initial_state();
    rec.start(0.0, &y0);
    let (t_end, y_end, stats) = if t_pulse > 0.0 {
        run_pulse(&mut sys, t_pulse, cfg, method, &mut rec).map_err(in_ms(tpm))?
    } else {
        close(&mut sys, 0.0, y0, cfg, method, &mut rec).map_err(in_ms(tpm))?
    };
    rec.finish(&y_end);
    let mut trajectory = Trajectory::default();
    for (t, y) in rec.t.iter().zip(&rec.y) {
        trajectory.push(&sys.sample(*t, y));
    }
    let mut samples = Trajectory::default();
    for (t, y) in times.iter().zip(&rec.samples) {
        samples.push(&sys.sample(*t, y));
    }
    let events = rec
        .events
        .iter()
        .map(|e| {
            let (sb, sa) = (sys.sample(e.t, &e.before), sys.sample(e.t, &e.after));
            EventRecord {
                t_s: sb.t_s,
                label: e.label,
                lift_before: sb.lift,
                lift_after: sa.lift,
                velocity_before_m_s: sb.velocity_m_s,
                velocity_after_m_s: sa.velocity_m_s,
            }
        })
        .collect();
    Ok(Injection {
        trajectory,
        samples,
        events,
        mass_mg: sys.mass_kg(&y_end) * 1e6,
        end_s: sys.sample(t_end, &y_end).t_s,
        opened: sys.opened(),
        choked: sys.choked(),
        stats,
    })
}

/// The injected mass of one pulse [mg] (no recording).
pub fn injected_mass_mg<const N: usize, S: PulsedInjector<N>>(
    model: &S,
    injection_time_ms: f64,
    cfg: &RunConfig,
) -> Result<f64, SolveError> {
    cfg.validate()?;
    check_pulse_ms("injection_time_ms", injection_time_ms)?;
    let tpm = model.time_per_ms();
    let method = cfg.method_in(tpm);
    let mut sys = model.clone();
    let y0 = sys.initial_state();
    let t_pulse = injection_time_ms * tpm;
    if t_pulse == 0.0 {
        let (_, y, _) = close(&mut sys, 0.0, y0, cfg, method, &mut NoObserver).map_err(in_ms(tpm))?;
        return Ok(sys.mass_kg(&y) * 1e6);
    }
    let (_, y, _) = run_pulse(&mut sys, t_pulse, cfg, method, &mut NoObserver).map_err(in_ms(tpm))?;
    Ok(sys.mass_kg(&y) * 1e6)
}

/// The opening phase with checkpoints: delegates to the model and clones it (mode + state) at
/// every checkpoint time.
struct Checkpointed<'a, const N: usize, S: PulsedInjector<N>> {
    inner: &'a mut S,
    times: &'a [f64],
    next: usize,
    snaps: Vec<(f64, State<N>, S)>,
}

impl<'a, const N: usize, S: PulsedInjector<N>> System<N> for Checkpointed<'a, N, S> {
    #[inline]
    fn rhs(&self, t: f64, y: &State<N>) -> State<N> {
        self.inner.rhs(t, y)
    }
    fn fastest_rate(&self) -> Option<f64> {
        self.inner.fastest_rate()
    }
    #[inline]
    fn n_events(&self) -> usize {
        self.inner.n_events()
    }
    #[inline]
    fn event(&self, k: usize, t: f64, y: &State<N>) -> (f64, crate::hybrid::system::Direction) {
        self.inner.event(k, t, y)
    }
    fn apply_event(&mut self, k: usize, t: f64, y: &mut State<N>, ctx: &EventCtx) -> EventOutcome {
        self.inner.apply_event(k, t, y, ctx)
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        let own = self.times[self.next..].iter().copied().find(|&c| c > t);
        match (own, self.inner.next_time_event(t)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
    fn apply_time_event(&mut self, t: f64, y: &mut State<N>, ctx: &EventCtx) -> EventOutcome {
        while self.next < self.times.len() && self.times[self.next] <= t {
            self.snaps.push((t, *y, self.inner.clone()));
            self.next += 1;
        }
        // The model's own time event (none in the opening phase) is a no-op unless it is due.
        let out = self.inner.apply_time_event(t, y, ctx);
        if out.label == "time" {
            // Only a copy was taken: the solver continues without a restart.
            EventOutcome::unchanged("checkpoint")
        } else {
            out
        }
    }
}

/// The injected-mass chart [mg] for `pulse_ms` (any order, duplicates allowed; results in the
/// given order). `parallel`: closing phases with rayon (bit-identical to serial).
pub fn chart<const N: usize, S: PulsedInjector<N>>(
    model: &S,
    pulse_ms: &[f64],
    cfg: &RunConfig,
    parallel: bool,
) -> Result<Vec<f64>, SolveError> {
    cfg.validate()?;
    if pulse_ms.is_empty() {
        return Err(SolveError::InvalidInput("injection_time_ms is empty; give at least one pulse length".into()));
    }
    for (k, &t) in pulse_ms.iter().enumerate() {
        check_pulse_ms(&format!("injection_time_ms[{k}]"), t)?;
    }
    let tpm = model.time_per_ms();
    let method = cfg.method_in(tpm);
    // Sorted unique checkpoint times (model units).
    let mut times: Vec<f64> = pulse_ms.iter().map(|t| t * tpm).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();

    let mut opening = model.clone();
    opening.set_pulse_end(f64::INFINITY);
    let y0 = opening.initial_state();
    let mut snaps: Vec<(f64, State<N>, S)> = Vec::with_capacity(times.len());
    let first_positive = times.iter().position(|&t| t > 0.0).unwrap_or(times.len());
    for _ in 0..first_positive {
        snaps.push((0.0, y0, opening.clone()));
    }
    if first_positive < times.len() {
        let t_last = times[times.len() - 1];
        let mut cp = Checkpointed { inner: &mut opening, times: &times[first_positive..], next: 0, snaps: Vec::new() };
        let sol = integrate(&mut cp, 0.0, y0, t_last, method, &cfg.options, &mut NoObserver).map_err(in_ms(tpm))?;
        let mut taken = std::mem::take(&mut cp.snaps);
        let missing = cp.times.len() - cp.next;
        drop(cp);
        // The last checkpoint(s) may coincide with the end of the integration.
        for _ in 0..missing {
            taken.push((sol.t, sol.y, opening.clone()));
        }
        snaps.extend(taken);
    }

    let close_one = |snap: &(f64, State<N>, S)| -> Result<f64, SolveError> {
        let (t, y, ref sys) = *snap;
        let mut sys = sys.clone();
        let (_, y_end, _) = close(&mut sys, t, y, cfg, method, &mut NoObserver).map_err(in_ms(tpm))?;
        Ok(sys.mass_kg(&y_end) * 1e6)
    };
    let masses: Vec<Result<f64, SolveError>> =
        if parallel { snaps.par_iter().map(close_one).collect() } else { snaps.iter().map(close_one).collect() };
    let masses: Vec<f64> = masses.into_iter().collect::<Result<_, _>>()?;
    // Back to the caller's order.
    let out = pulse_ms
        .iter()
        .map(|t| {
            let tm = t * tpm;
            let k = times.partition_point(|&c| c < tm);
            masses[k.min(masses.len() - 1)]
        })
        .collect();
    Ok(out)
}

/// One item of a 2-D sweep: a parameter set with its effects at one rail pressure [Pa].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepItem {
    pub params: DimensionlessParams,
    pub effects: GasEffects,
    pub pressure: f64,
}

/// 2-D sweep: items x pulse lengths, parallel across items (and within each chart), one
/// `Result` per item (no panic crosses rayon; a bad item does not spoil the others).
pub fn sweep(items: &[SweepItem], pulse_ms: &[f64], cfg: &RunConfig) -> Vec<Result<Vec<f64>, SolveError>> {
    items
        .par_iter()
        .map(|it| {
            let model = GasInjector::new(&it.params, &it.effects, it.pressure)?;
            chart(&model, pulse_ms, cfg, true)
        })
        .collect()
}

/// 2-D sweep over rail pressures [Pa] for one parameter set.
pub fn sweep_pressures(
    params: &DimensionlessParams,
    effects: &GasEffects,
    pressures: &[f64],
    pulse_ms: &[f64],
    cfg: &RunConfig,
) -> Vec<Result<Vec<f64>, SolveError>> {
    let items: Vec<SweepItem> =
        pressures.iter().map(|&pressure| SweepItem { params: *params, effects: *effects, pressure }).collect();
    sweep(&items, pulse_ms, cfg)
}

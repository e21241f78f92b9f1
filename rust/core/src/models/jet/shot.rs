//! One shot of the jet injector: run the model, record its trajectories (every accepted step,
//! and/or dense samples at requested times from the step interpolants), and summarise it.
//!
//! Summary (spec task list): time to first jet, peak and steady jet speed (steady = time mean
//! over the last third of the pulse), delivered volume, peak pressure, peak current, stroke.
//! Peaks are taken at the step ends and three interior Gauss points of every step, refined by
//! successive parabolic interpolation on the interpolant; the steady mean and the refill volume
//! are 3-point Gauss-Legendre integrals on the interpolants; the first-jet time is bisected on
//! the interpolant.

use super::energy::{EnergyAudit, EnergyBudget};
use super::model::JetInjector;
use super::orifice;
use super::params::JetParams;
use super::quadrature::{integrate, GL3};
use super::state::{JetState, JetVars, CURRENT, DELIVERED, JET_N, PRESSURE, SCALE, TIP_POS, TIP_VEL};
use crate::error::{short, SolveError};
use crate::hybrid::record::Recorder;
use crate::error::TimeUnit;
use crate::solver::{integrate as solve, Method, Options, Stats};
use crate::hybrid::system::{Observer, State};

/// How to run a shot.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// End of the run (s).
    pub t_end_s: f64,
    pub method: Method,
    pub solver: Options,
    /// Keep every accepted step (with the state after each reset at its event time).
    pub record_steps: bool,
    /// Dense samples at these times (s), non-decreasing within [0, t_end_s]; empty for none.
    pub sample_times_s: Vec<f64>,
    /// Integrate the energy budget alongside (costs five extra state evaluations per step).
    pub energy_audit: bool,
    /// The jet counts as started when v_jet first reaches this speed (m/s).
    pub first_jet_threshold_m_s: f64,
}

/// Default absolute tolerance for a relative tolerance `rtol`, in the state's solver units
/// (A, mm, m/s, MPa, uL, N; see [`super::state`]).
pub fn default_atol(rtol: f64) -> f64 {
    1e-3 * rtol
}

impl SimOptions {
    /// DOPRI5 at `rtol` (atol = [`default_atol`]), every step recorded, no samples, no audit,
    /// first jet at 1 m/s.
    pub fn new(t_end_s: f64, rtol: f64) -> Self {
        SimOptions {
            t_end_s,
            method: Method::Dopri5 { rtol, atol: default_atol(rtol) },
            solver: Options::default(),
            record_steps: true,
            sample_times_s: Vec::new(),
            energy_audit: false,
            first_jet_threshold_m_s: 1.0,
        }
    }

    /// Summary only: no trajectories.
    pub fn summary_only(mut self) -> Self {
        self.record_steps = false;
        self.sample_times_s.clear();
        self
    }

    fn validate(&self) -> Result<(), SolveError> {
        if !(self.t_end_s.is_finite() && self.t_end_s > 0.0) {
            return Err(SolveError::InvalidInput(format!("t_end = {} s must be a finite number > 0", short(self.t_end_s))));
        }
        self.method.validate()?;
        for (i, &t) in self.sample_times_s.iter().enumerate() {
            if !(t.is_finite() && (0.0..=self.t_end_s).contains(&t)) {
                return Err(SolveError::InvalidInput(format!(
                    "sample time[{i}] = {} s is outside the allowed range [0, t_end = {} s]",
                    short(t),
                    short(self.t_end_s)
                )));
            }
            if i > 0 && t < self.sample_times_s[i - 1] {
                return Err(SolveError::InvalidInput(format!(
                    "sample times must be non-decreasing: time[{i}] = {} s < time[{}] = {} s",
                    short(t),
                    i - 1,
                    short(self.sample_times_s[i - 1])
                )));
            }
        }
        let thr = self.first_jet_threshold_m_s;
        if !(thr.is_finite() && thr > 0.0) {
            return Err(SolveError::InvalidInput(format!(
                "first-jet threshold = {} m/s must be a finite number > 0",
                short(thr)
            )));
        }
        Ok(())
    }
}

/// Trajectories in SI, one entry per recorded time. `pressure_pa` is P+ = max(P, 0), the
/// pressure every fluid law applies: step ends never carry P < 0 (the `pressure_zero` event
/// resets it), but a step's interpolant can dip below zero by about the absolute tolerance
/// between two event samples, and dense samples would show that round-off.
///
/// `delivered_m3` is the running maximum of the integrated volume ([`monotone_volume`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub t_s: Vec<f64>,
    pub voltage_v: Vec<f64>,
    pub current_a: Vec<f64>,
    pub coil_pos_m: Vec<f64>,
    pub coil_vel_m_s: Vec<f64>,
    pub tip_pos_m: Vec<f64>,
    pub tip_vel_m_s: Vec<f64>,
    pub pressure_pa: Vec<f64>,
    pub delivered_m3: Vec<f64>,
    pub eddy_force_n: Vec<f64>,
    pub semi_1_a: Vec<f64>,
    pub semi_2_a: Vec<f64>,
    pub motor_force_n: Vec<f64>,
    pub friction_force_n: Vec<f64>,
    pub jet_speed_m_s: Vec<f64>,
    pub flow_m3_s: Vec<f64>,
    pub tip_compression_m: Vec<f64>,
}

impl Trajectory {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Trajectory {
            t_s: v(),
            voltage_v: v(),
            current_a: v(),
            coil_pos_m: v(),
            coil_vel_m_s: v(),
            tip_pos_m: v(),
            tip_vel_m_s: v(),
            pressure_pa: v(),
            delivered_m3: v(),
            eddy_force_n: v(),
            semi_1_a: v(),
            semi_2_a: v(),
            motor_force_n: v(),
            friction_force_n: v(),
            jet_speed_m_s: v(),
            flow_m3_s: v(),
            tip_compression_m: v(),
        }
    }

    fn push(&mut self, model: &JetInjector, t: f64, y: &JetState) {
        let e = model.terms_at(t, y);
        let x = &e.x;
        self.t_s.push(t);
        self.voltage_v.push(e.volts);
        self.current_a.push(x.current_a);
        self.coil_pos_m.push(x.coil_pos_m);
        self.coil_vel_m_s.push(x.coil_vel_m_s);
        self.tip_pos_m.push(x.tip_pos_m);
        self.tip_vel_m_s.push(x.tip_vel_m_s);
        self.pressure_pa.push(e.pressure);
        self.delivered_m3.push(monotone_volume(self.delivered_m3.last().copied(), x.delivered_m3));
        self.eddy_force_n.push(x.eddy_force_n);
        self.semi_1_a.push(x.semi_1_a);
        self.semi_2_a.push(x.semi_2_a);
        self.motor_force_n.push(e.motor_force);
        self.friction_force_n.push(model.friction_force(&e));
        self.jet_speed_m_s.push(e.jet_speed);
        self.flow_m3_s.push(e.flow);
        self.tip_compression_m.push(e.compression);
    }

    /// A point with no data (a sample time after the run stopped early): NaN everywhere.
    fn push_missing(&mut self, t: f64) {
        self.t_s.push(t);
        for (_, col) in self.columns_mut().into_iter().skip(1) {
            col.push(f64::NAN);
        }
    }

    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Every column with its name (SI units in the name), time first.
    pub fn columns(&self) -> [(&'static str, &[f64]); 17] {
        [
            ("t_s", &self.t_s),
            ("voltage_V", &self.voltage_v),
            ("current_A", &self.current_a),
            ("coil_position_m", &self.coil_pos_m),
            ("coil_velocity_m_s", &self.coil_vel_m_s),
            ("tip_position_m", &self.tip_pos_m),
            ("tip_velocity_m_s", &self.tip_vel_m_s),
            ("pressure_Pa", &self.pressure_pa),
            ("delivered_volume_m3", &self.delivered_m3),
            ("eddy_force_N", &self.eddy_force_n),
            ("semi_current_1_A", &self.semi_1_a),
            ("semi_current_2_A", &self.semi_2_a),
            ("motor_force_N", &self.motor_force_n),
            ("friction_force_N", &self.friction_force_n),
            ("jet_speed_m_s", &self.jet_speed_m_s),
            ("flow_m3_s", &self.flow_m3_s),
            ("tip_compression_m", &self.tip_compression_m),
        ]
    }

    fn columns_mut(&mut self) -> [(&'static str, &mut Vec<f64>); 17] {
        [
            ("t_s", &mut self.t_s),
            ("voltage_V", &mut self.voltage_v),
            ("current_A", &mut self.current_a),
            ("coil_position_m", &mut self.coil_pos_m),
            ("coil_velocity_m_s", &mut self.coil_vel_m_s),
            ("tip_position_m", &mut self.tip_pos_m),
            ("tip_velocity_m_s", &mut self.tip_vel_m_s),
            ("pressure_Pa", &mut self.pressure_pa),
            ("delivered_volume_m3", &mut self.delivered_m3),
            ("eddy_force_N", &mut self.eddy_force_n),
            ("semi_current_1_A", &mut self.semi_1_a),
            ("semi_current_2_A", &mut self.semi_2_a),
            ("motor_force_N", &mut self.motor_force_n),
            ("friction_force_N", &mut self.friction_force_n),
            ("jet_speed_m_s", &mut self.jet_speed_m_s),
            ("flow_m3_s", &mut self.flow_m3_s),
            ("tip_compression_m", &mut self.tip_compression_m),
        ]
    }
}

/// The delivered volume to report after `previous`: the volume integrated so far, never below
/// what was already reported. The exact volume cannot decrease (its rate is the orifice flow,
/// never negative), but DOPRI5's fifth weight is negative (b5 = -2187/6784) and its
/// interpolant is not monotone, so a step's increment can fall below zero by up to its local
/// error: ~1e-12 uL after 30 ms of stick-slip at the default tolerance, far inside atol.
#[inline]
pub fn monotone_volume(previous: Option<f64>, integrated: f64) -> f64 {
    previous.map_or(integrated, |v| v.max(integrated))
}

/// The headline numbers of a shot (SI). `None` where a quantity is not defined for the run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShotSummary {
    /// First time the jet speed reaches the threshold (default 1 m/s); `None` if never.
    pub time_to_first_jet_s: Option<f64>,
    pub peak_jet_speed_m_s: f64,
    pub time_of_peak_jet_s: f64,
    /// Time mean of the jet speed over the last third of the pulse; `None` without a pulse
    /// (zero voltage) or when the run ends before the end of that window.
    pub steady_jet_speed_m_s: Option<f64>,
    /// Delivered volume at the end of the run (the largest integrated value, see
    /// [`monotone_volume`]).
    pub delivered_volume_m3: f64,
    pub peak_pressure_pa: f64,
    /// Largest |I|.
    pub peak_current_a: f64,
    /// Largest tip advance y2.
    pub max_tip_advance_m: f64,
    /// Tip advance at the end of the pulse; `None` without a pulse or if the run ends before.
    pub tip_advance_at_pulse_end_m: Option<f64>,
    /// Volume taken up behind the retracting tip while P is held at 0 (volume balance).
    pub refill_volume_m3: f64,
    pub final_time_s: f64,
}

/// A logged event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JetEvent {
    pub t_s: f64,
    pub label: &'static str,
}

/// Everything a shot returns.
#[derive(Clone, Debug)]
pub struct JetShot {
    /// Every accepted step end (when recorded).
    pub steps: Option<Trajectory>,
    /// Dense samples at the requested times (when requested); NaN after an early stop.
    pub samples: Option<Trajectory>,
    pub events: Vec<JetEvent>,
    pub summary: ShotSummary,
    pub final_state: JetVars,
    /// The run was ended by an event (`ampoule_empty`) before t_end.
    pub stopped_early: bool,
    pub stats: Stats,
    pub energy: Option<EnergyBudget>,
}

/// Running summary of a shot, fed by the observer.
#[derive(Clone, Debug)]
struct SummaryAcc {
    params: JetParams,
    threshold: f64,
    window: Option<(f64, f64)>,
    steady_window: Option<(f64, f64)>,
    s: ShotSummary,
    steady_integral: f64,
    steady_covered: f64,
    started: bool,
}

/// The largest of `vals` at `ts` (increasing), refined by successive parabolic interpolation on
/// `f` inside the bracket of the best sample (three steps, one evaluation each).
fn refine_max(ts: &[f64; 5], vals: &[f64; 5], f: impl Fn(f64) -> f64) -> (f64, f64) {
    let k = (0..5).fold(0, |b, i| if vals[i] > vals[b] { i } else { b });
    let (lo, hi) = (ts[k.saturating_sub(1)], ts[(k + 1).min(4)]);
    let c = k.clamp(1, 3);
    let mut pts = [(ts[c - 1], vals[c - 1]), (ts[c], vals[c]), (ts[c + 1], vals[c + 1])];
    let mut best = (ts[k], vals[k]);
    for _ in 0..3 {
        let [(ta, fa), (tb, fb), (tc, fc)] = pts;
        let num = (tb - ta).powi(2) * (fb - fc) - (tb - tc).powi(2) * (fb - fa);
        let den = (tb - ta) * (fb - fc) - (tb - tc) * (fb - fa);
        if den == 0.0 {
            break;
        }
        let tv = tb - 0.5 * num / den;
        if !(tv > lo && tv < hi) || pts.iter().any(|p| p.0 == tv) {
            break;
        }
        let fv = f(tv);
        if fv > best.1 {
            best = (tv, fv);
        }
        // Keep the three best points, in time order.
        let mut four = [pts[0], pts[1], pts[2], (tv, fv)];
        four.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut three = [four[0], four[1], four[2]];
        three.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts = three;
    }
    best
}

impl SummaryAcc {
    fn jet(&self, y: &JetState) -> f64 {
        orifice::jet_speed(&self.params, y[PRESSURE] * SCALE[PRESSURE])
    }

    fn point(&mut self, t: f64, y: &JetState) {
        let pr = y[PRESSURE] * SCALE[PRESSURE];
        if pr > self.s.peak_pressure_pa {
            self.s.peak_pressure_pa = pr;
            self.s.peak_jet_speed_m_s = orifice::jet_speed(&self.params, pr);
            self.s.time_of_peak_jet_s = t;
        }
        self.s.peak_current_a = self.s.peak_current_a.max(y[CURRENT].abs());
        self.s.max_tip_advance_m = self.s.max_tip_advance_m.max(y[TIP_POS] * SCALE[TIP_POS]);
        self.s.delivered_volume_m3 = monotone_volume(Some(self.s.delivered_volume_m3), y[DELIVERED] * SCALE[DELIVERED]);
    }

    fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<JET_N>) {
        if !self.started {
            self.started = true;
            self.point(t0, &dense(t0));
        }
        let h = t1 - t0;
        let ts = [t0, t0 + GL3[0].0 * h, t0 + GL3[1].0 * h, t0 + GL3[2].0 * h, t1];
        let ys = ts.map(dense);

        // Peaks (the jet speed is monotone in P, so it peaks with the pressure).
        let col = |i: usize, scale: f64| ys.each_ref().map(|y| y[i] * scale);
        let pr = col(PRESSURE, SCALE[PRESSURE]);
        if pr.iter().any(|&v| v > self.s.peak_pressure_pa) {
            let (t, v) = refine_max(&ts, &pr, |t| dense(t)[PRESSURE] * SCALE[PRESSURE]);
            if v > self.s.peak_pressure_pa {
                self.s.peak_pressure_pa = v;
                self.s.peak_jet_speed_m_s = orifice::jet_speed(&self.params, v);
                self.s.time_of_peak_jet_s = t;
            }
        }
        let cur = ys.each_ref().map(|y| y[CURRENT].abs());
        if cur.iter().any(|&v| v > self.s.peak_current_a) {
            let (_, v) = refine_max(&ts, &cur, |t| dense(t)[CURRENT].abs());
            self.s.peak_current_a = self.s.peak_current_a.max(v);
        }
        let tip = col(TIP_POS, SCALE[TIP_POS]);
        if tip.iter().any(|&v| v > self.s.max_tip_advance_m) {
            let (_, v) = refine_max(&ts, &tip, |t| dense(t)[TIP_POS] * SCALE[TIP_POS]);
            self.s.max_tip_advance_m = self.s.max_tip_advance_m.max(v);
        }

        if self.s.time_to_first_jet_s.is_none() {
            for k in 1..5 {
                if self.jet(&ys[k - 1]) < self.threshold && self.jet(&ys[k]) >= self.threshold {
                    // Bisect on the interpolant for the crossing.
                    let (mut a, mut b) = (ts[k - 1], ts[k]);
                    for _ in 0..60 {
                        let m = 0.5 * (a + b);
                        if self.jet(&dense(m)) >= self.threshold {
                            b = m;
                        } else {
                            a = m;
                        }
                    }
                    self.s.time_to_first_jet_s = Some(b);
                    break;
                }
            }
        }
        if let Some((a, b)) = self.steady_window {
            let (lo, hi) = (t0.max(a), t1.min(b));
            if hi > lo {
                self.steady_integral += integrate(&GL3, lo, hi, |t| self.jet(&dense(t)));
                self.steady_covered += hi - lo;
            }
        }
        if let Some((_, end)) = self.window {
            if t0 <= end && end <= t1 && self.s.tip_advance_at_pulse_end_m.is_none() {
                self.s.tip_advance_at_pulse_end_m = Some(dense(end)[TIP_POS] * SCALE[TIP_POS]);
            }
        }
        // Refill: while P is held at exactly 0 and the tip retracts, the fluid follows it.
        let area = self.params.piston_area_m2;
        self.s.refill_volume_m3 += integrate(&GL3, t0, t1, |t| {
            let y = dense(t);
            if y[PRESSURE] <= 0.0 {
                area * (-y[TIP_VEL]).max(0.0)
            } else {
                0.0
            }
        });
        self.s.delivered_volume_m3 = monotone_volume(Some(self.s.delivered_volume_m3), ys[4][DELIVERED] * SCALE[DELIVERED]);
        self.s.final_time_s = t1;
    }
}

/// The observer of a shot: the generic recorder, the summary and (optionally) the energy audit.
struct ShotObserver {
    rec: Recorder<JET_N>,
    acc: SummaryAcc,
    audit: Option<EnergyAudit>,
}

impl Observer<JET_N> for ShotObserver {
    fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<JET_N>) {
        self.rec.step(t0, t1, dense);
        self.acc.step(t0, t1, dense);
        if let Some(a) = self.audit.as_mut() {
            a.step(t0, t1, dense);
        }
    }

    fn event(&mut self, t: f64, label: &'static str, before: &State<JET_N>, after: &State<JET_N>) {
        self.rec.event(t, label, before, after);
        self.acc.point(t, after);
        if let Some(a) = self.audit.as_mut() {
            a.event(t, label, before, after);
        }
    }
}

/// Run one shot of `model` from rest at t = 0.
pub fn simulate(model: &JetInjector, opts: &SimOptions) -> Result<JetShot, SolveError> {
    opts.validate()?;
    let mut sys = model.clone();
    let y0 = sys.start(0.0);
    let p = model.params();
    // The pulse as the drive defines it (not cut at t_end; a trace that never returns to zero
    // is taken to pulse until t_end).
    let window =
        model.drive().pulse_window(0.0, f64::INFINITY).map(|(a, b)| (a, if b.is_finite() { b } else { opts.t_end_s }));
    let steady_window = window.map(|(a, b)| (b - (b - a) / 3.0, b));
    let mut obs = ShotObserver {
        rec: Recorder::new(opts.record_steps, opts.sample_times_s.clone()),
        acc: SummaryAcc {
            params: *p,
            threshold: opts.first_jet_threshold_m_s,
            window,
            steady_window,
            s: ShotSummary::default(),
            steady_integral: 0.0,
            steady_covered: 0.0,
            started: false,
        },
        audit: opts.energy_audit.then(|| EnergyAudit::new(&sys)),
    };
    obs.rec.start(0.0, &y0);
    let sol = solve(&mut sys, 0.0, y0, opts.t_end_s, opts.method, &opts.solver, &mut obs)
        .map_err(|e| e.in_time_unit(1.0, TimeUnit::Seconds))?;
    let stopped_early = sol.stopped_by_event && sol.t < opts.t_end_s;

    let mut summary = obs.acc.s;
    summary.final_time_s = sol.t;
    if let Some((_, b)) = steady_window {
        // The mean needs the whole window.
        if obs.acc.steady_covered > 0.0 && sol.t >= b {
            summary.steady_jet_speed_m_s = Some(obs.acc.steady_integral / obs.acc.steady_covered);
        }
    }

    let steps = opts.record_steps.then(|| {
        let mut tr = Trajectory::with_capacity(obs.rec.t.len());
        for (t, y) in obs.rec.t.iter().zip(obs.rec.y.iter()) {
            tr.push(model, *t, y);
        }
        tr
    });
    let samples = (!opts.sample_times_s.is_empty()).then(|| {
        let mut tr = Trajectory::with_capacity(opts.sample_times_s.len());
        for (i, &t) in opts.sample_times_s.iter().enumerate() {
            match obs.rec.samples.get(i) {
                Some(y) if t <= sol.t => tr.push(model, t, y),
                _ => tr.push_missing(t),
            }
        }
        tr
    });
    let events = obs.rec.events.iter().map(|e| JetEvent { t_s: e.t, label: e.label }).collect();
    Ok(JetShot {
        steps,
        samples,
        events,
        summary,
        final_state: JetVars::from_state(&sol.y),
        stopped_early,
        stats: sol.stats,
        energy: obs.audit.map(|a| a.budget()),
    })
}

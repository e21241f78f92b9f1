//! What one injection gives back: the trajectory in SI (recorded by [`crate::hybrid::record::Recorder`]
//! from the solver's observer: every accepted step end, every reset, and optional dense samples
//! at requested times through the step interpolants) and the event log.

use crate::Stats;

/// One point of a trajectory in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    /// X = x / x_max in [0, 1]
    pub lift: f64,
    pub lift_m: f64,
    pub velocity_m_s: f64,
    pub current_a: f64,
    pub mass_flow_kg_s: f64,
    /// cumulative injected mass
    pub mass_kg: f64,
    /// rail pressure (constant p_set unless `rail_pressure_drop`)
    pub pressure_pa: f64,
}

/// A trajectory as columns. Times are non-decreasing; a reset appears as two points at the same
/// time (before, after).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub t_s: Vec<f64>,
    pub lift: Vec<f64>,
    pub lift_mm: Vec<f64>,
    pub velocity_m_s: Vec<f64>,
    pub current_a: Vec<f64>,
    /// mg/ms (= kg/s * 1e3)
    pub mass_flow_mg_per_ms: Vec<f64>,
    pub mass_mg: Vec<f64>,
    pub pressure_bar: Vec<f64>,
}

impl Trajectory {
    pub fn push(&mut self, s: &Sample) {
        self.t_s.push(s.t_s);
        self.lift.push(s.lift);
        self.lift_mm.push(s.lift_m * 1e3);
        self.velocity_m_s.push(s.velocity_m_s);
        self.current_a.push(s.current_a);
        self.mass_flow_mg_per_ms.push(s.mass_flow_kg_s * 1e3);
        self.mass_mg.push(s.mass_kg * 1e6);
        self.pressure_bar.push(s.pressure_pa * 1e-5);
    }
    pub fn len(&self) -> usize {
        self.t_s.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

/// One entry of the event log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventRecord {
    pub t_s: f64,
    /// "release_seat", "impact_stop", "rest_stop", "impact_seat", "rest_seat", "branch_plus",
    /// "branch_minus", "pulse_end", "stick", "slip", "reverse", "release_stop", "force_peak"
    pub label: &'static str,
    pub lift_before: f64,
    pub lift_after: f64,
    pub velocity_before_m_s: f64,
    pub velocity_after_m_s: f64,
}

/// One simulated injection.
#[derive(Clone, Debug, PartialEq)]
pub struct Injection {
    /// Every accepted step end and every reset.
    pub trajectory: Trajectory,
    /// Dense samples at the requested times (empty when none were requested).
    pub samples: Trajectory,
    pub events: Vec<EventRecord>,
    /// The injected mass of the pulse [mg] (eq. 16, closing bounces included).
    pub mass_mg: f64,
    /// When the needle came to rest on the seat for good [s].
    pub end_s: f64,
    /// The needle left the seat at least once.
    pub opened: bool,
    /// p / p_amb above the critical ratio, as eq. 15 assumes.
    pub choked: bool,
    pub stats: Stats,
}

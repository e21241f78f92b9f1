//! The SAME base model as [`super::model`], written in SI (seconds, metres, amperes): eq. 8 for
//! the needle, the R-L circuit with back-EMF for the coil, eq. 15 for the flow. No effects. It
//! exists to check the nondimensionalisation: both forms must give the same chart.
//!
//! State `[x (m), v (m/s), i (A), m (kg)]`.
//! - eq. 8: M x'' = F_em(i) - k (x + delta) - (p S_eq - p_amb S) - c v - F_fr s;
//! - eq. 6: F_em = (c1 + c2 i)^2 on the branch of Fig. 7 (switch at i = i_g, an event);
//! - eq. 13 in SI: L di/dt = V - R i - (emf1 + emf2 i) v while the supply is on; i = 0 at the pulse end;
//! - eq. 12: v+ = -sqrt(xi) v- at x = 0 and x = x_max;
//! - section 3.1 / eq. 17: on the seat the release margin is min(F_em(i) - F_em(i0), F_net - F_fr);
//! - eq. 15-16: dm/dt = A_FO (x / x_max) p f(nu) / sqrt(R' T).

use super::chart::PulsedInjector;
use super::model::{REST_SPEED, REST_STEPS};
use super::output::Sample;
use super::params::{check_pressure, CoilBranch, PhysicalParams};
use crate::hybrid::contact::{Contact, ContactConfig, ContactEvent, Forces, Motion, Stop};
use crate::error::SolveError;
use crate::hybrid::system::{Direction, EventCtx, EventOutcome, State, System};

/// The base gas injector in SI.
#[derive(Clone, Debug)]
pub struct GasInjectorSi {
    p: PhysicalParams,
    pressure: f64,
    /// p S_eq - p_amb S + k delta: the constant closing force [N]
    closing: f64,
    /// F_em(i0) [N]
    f_release: f64,
    /// full-open mass flow [kg/s]
    mdot_full: f64,
    contact: Contact,
    plus: bool,
    supply_on: bool,
    left_seat: bool,
    pulse_end: f64,
}

#[inline]
fn sq(x: f64) -> f64 {
    x * x
}

impl GasInjectorSi {
    pub fn new(params: &PhysicalParams, pressure: f64) -> Result<Self, SolveError> {
        params.validate()?;
        check_pressure(pressure, params.conditions.ambient_pressure)?;
        let p = *params;
        let c = &p.conditions;
        let i0 = p.release.i0(pressure, c.ambient_pressure);
        let b = if i0 >= p.i_g { &p.plus } else { &p.minus };
        let w = p.omega_n();
        let cfg = ContactConfig {
            mass: p.mass,
            lower: Some(0.0),
            upper: Some(p.x_max),
            e_lower: p.xi.sqrt(),
            e_upper: p.xi.sqrt(),
            friction: p.friction > 0.0,
            // The same thresholds as the dimensionless model, in m/s.
            rest_speed: REST_SPEED * p.x_max * w,
            rest_steps: REST_STEPS,
        };
        let mut sys = GasInjectorSi {
            p,
            pressure,
            closing: pressure * p.area_equivalent - c.ambient_pressure * p.area_ambient + p.stiffness * p.preload,
            f_release: sq(b.c1 + b.c2 * i0),
            mdot_full: p.a_fo * pressure * c.gas.flow_function() / (c.gas.r_specific * c.temperature).sqrt(),
            contact: Contact::new(cfg, Motion::Resting(Stop::Lower)),
            plus: false,
            supply_on: true,
            left_seat: false,
            pulse_end: f64::INFINITY,
        };
        let y0 = sys.initial_state();
        let f = sys.forces(&y0);
        sys.contact.motion = Contact::initial_motion(&cfg, 0.0, 0.0, &f);
        Ok(sys)
    }

    #[inline]
    fn branch(&self) -> &CoilBranch {
        if self.plus {
            &self.p.plus
        } else {
            &self.p.minus
        }
    }

    #[inline]
    fn applied(&self, y: &State<4>) -> f64 {
        let b = self.branch();
        sq(b.c1 + b.c2 * y[2]) - self.p.stiffness * y[0] - self.closing - self.p.damping * y[1]
    }

    fn forces(&self, y: &State<4>) -> Forces {
        let applied = self.applied(y);
        let b = self.branch();
        let ff = self.p.friction;
        Forces {
            applied,
            kinetic: ff,
            static_bound: ff,
            release_lower: (sq(b.c1 + b.c2 * y[2]) - self.f_release).min(applied - ff),
            release_upper: -applied - ff,
        }
    }

    fn settle(&mut self, y: &State<4>) {
        if y[1] != 0.0 {
            return;
        }
        let f = self.forces(y);
        let before = self.contact.motion;
        self.contact.motion = match before {
            Motion::Resting(Stop::Lower) if f.release_lower > 0.0 => Motion::Free(1),
            Motion::Resting(Stop::Upper) if f.release_upper > 0.0 => Motion::Free(-1),
            Motion::Resting(s) => Motion::Resting(s),
            Motion::Stuck => self.contact.after_zero_velocity(&f),
            Motion::Free(_) => Contact::initial_motion(&self.contact.cfg, y[0], 0.0, &f),
        };
        if before == Motion::Resting(Stop::Lower) && self.contact.motion != before {
            self.left_seat = true;
        }
    }

    fn closed_for_good(&self) -> bool {
        !self.supply_on && self.contact.motion == Motion::Resting(Stop::Lower)
    }
}

impl System<4> for GasInjectorSi {
    fn rhs(&self, _t: f64, y: &State<4>) -> State<4> {
        let mut dy = State::<4>::zeros();
        if let Motion::Free(_) = self.contact.motion {
            let applied = self.applied(y);
            dy[0] = y[1];
            let f = Forces { applied, kinetic: self.p.friction, static_bound: self.p.friction, ..Forces::default() };
            dy[1] = self.contact.acceleration(&f, y[0], y[1]);
        }
        if self.supply_on {
            let b = self.branch();
            let v = self.p.conditions.supply_voltage;
            dy[2] = (v - self.p.resistance * y[2] - (b.emf1 + b.emf2 * y[2]) * y[1]) / b.inductance;
        }
        // Unclamped, as in the dimensionless model (smooth across the stops for the interpolant).
        dy[3] = self.mdot_full * (y[0] / self.p.x_max);
        dy
    }

    fn n_events(&self) -> usize {
        self.contact.n_events() + self.supply_on as usize
    }

    fn event(&self, k: usize, _t: f64, y: &State<4>) -> (f64, Direction) {
        let nc = self.contact.n_events();
        if k < nc {
            let needs = matches!(self.contact.kind(k), ContactEvent::Release(_) | ContactEvent::Slip(_));
            let f = if needs { self.forces(y) } else { Forces::default() };
            return self.contact.event(k, y[0], y[1], &f);
        }
        let g = y[2] - self.p.i_g;
        if self.plus {
            (g, Direction::Falling)
        } else {
            (g, Direction::Rising)
        }
    }

    fn apply_event(&mut self, k: usize, _t: f64, y: &mut State<4>, ctx: &EventCtx) -> EventOutcome {
        let nc = self.contact.n_events();
        if k < nc {
            let mut at_rest = *y;
            at_rest[1] = 0.0;
            if let ContactEvent::Impact(stop) = self.contact.kind(k) {
                at_rest[0] = if stop == Stop::Lower { 0.0 } else { self.p.x_max };
            }
            let f = self.forces(&at_rest);
            let (mut x, mut v) = (y[0], y[1]);
            let label = self.contact.apply(k, &mut x, &mut v, &f, ctx);
            y[0] = x;
            y[1] = v;
            if let Some(c) = self.contact.cascade.filter(|c| c.stop == Stop::Lower) {
                // The flow of the cascade's remaining bounces, as in the dimensionless model.
                y[3] += self.mdot_full / self.p.x_max * c.excursion;
            }
            if label == "release_lower" {
                self.left_seat = true;
            }
            return if self.closed_for_good() { EventOutcome::stop(label) } else { EventOutcome::go(label) };
        }
        self.plus = !self.plus;
        self.settle(y);
        EventOutcome::go(if self.plus { "branch_plus" } else { "branch_minus" })
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        if self.supply_on && self.pulse_end.is_finite() && self.pulse_end > t {
            Some(self.pulse_end)
        } else {
            None
        }
    }

    fn apply_time_event(&mut self, t: f64, y: &mut State<4>, _ctx: &EventCtx) -> EventOutcome {
        if self.supply_on && self.pulse_end.is_finite() && t >= self.pulse_end {
            return self.end_pulse(t, y);
        }
        EventOutcome::go("time")
    }
}

impl PulsedInjector<4> for GasInjectorSi {
    fn time_per_ms(&self) -> f64 {
        1e-3
    }
    fn initial_state(&self) -> State<4> {
        State::<4>::zeros()
    }
    fn set_pulse_end(&mut self, t: f64) {
        self.pulse_end = t;
    }
    fn end_pulse(&mut self, _t: f64, y: &mut State<4>) -> EventOutcome {
        self.supply_on = false;
        self.pulse_end = f64::INFINITY;
        y[2] = 0.0;
        self.plus = false;
        self.settle(y);
        if self.closed_for_good() {
            EventOutcome::stop("pulse_end")
        } else {
            EventOutcome::go("pulse_end")
        }
    }
    fn mass_kg(&self, y: &State<4>) -> f64 {
        y[3]
    }
    fn sample(&self, t: f64, y: &State<4>) -> Sample {
        Sample {
            t_s: t,
            lift: y[0] / self.p.x_max,
            lift_m: y[0],
            velocity_m_s: y[1],
            current_a: y[2],
            mass_flow_kg_s: self.mdot_full * (y[0] / self.p.x_max),
            mass_kg: y[3],
            pressure_pa: self.pressure,
        }
    }
    fn opened(&self) -> bool {
        self.left_seat
    }
    fn choked(&self) -> bool {
        let c = &self.p.conditions;
        self.pressure / c.ambient_pressure >= c.gas.critical_pressure_ratio()
    }
}

//! The gas injector of paper 001 in its dimensionless form, as a hybrid [`System`].
//!
//! Time is theta = omega_n t; the state is
//! `[X, X', I, Q, F, Pi]` (all O(1) so that one absolute tolerance suits every component):
//! - X = x / x_max (lift), X' = dX/dtheta, I = i / (V/R) (eq. 9);
//! - Q = integral of (flow-area factor * Pi) dtheta, the injected mass in units of the mass scale
//!   A_FO p_set f(nu) / (sqrt(R' T) omega_n) (eq. 16);
//! - F = the lagged electromagnetic force (`eddy_current_lag`; constant 0 when the effect is off);
//! - Pi = p / p_set, the rail pressure ratio (`rail_pressure_drop`; constant 1 when off).
//!
//! Equations (docs/models/gas.md, "Equations"):
//! - free flight, eq. 10: X'' = (g1 + g2 I)^2 - g3 P + g5 - X - 2 zeta X' - g4 s;
//! - current with the supply on, eq. 13: I' = (1 - I - (l1 + l2 I) X') / Theta;
//! - branches "-" (I < I_g) and "+" (I >= I_g) of Fig. 7; the switch is an event both ways;
//! - impacts at X = 0 and X = 1, eq. 12: X'+ = -sqrt(xi) X'- ([`crate::hybrid::contact::Contact`] with a
//!   rest speed of [`REST_SPEED`] and the fixed-step rest rule of [`REST_STEPS`] steps); a cascade
//!   the method no longer resolves rests with its remaining bounces summed in closed form, their
//!   flow on the seat added to Q (docs/numerics.md, "The end of a bounce cascade");
//! - Coulomb friction g4 with stick-slip (Contact's Karnopp machine);
//! - closed-seat hold (section 3.1 and eq. 17): on the seat the release margin is
//!   min(F_em - F_em(I0), F_net - g4), I0 = i0(p) / (V/R);
//! - the pulse end is a time event: I = 0 at once (paper section 1) unless `current_decay`;
//! - after the pulse the run stops as soon as the needle rests on the seat.

use super::effects::{GasEffects, RAIL_REGULATOR_TAU_MS};
use super::extra::{GasExtraTerms, GasInputs};
use super::params::{check_pressure, BranchGroups, DimensionlessParams};
use crate::hybrid::contact::{Contact, ContactConfig, ContactEvent, Forces, Motion, Stop};
use crate::error::SolveError;
use crate::hybrid::system::{Direction, EventCtx, EventOutcome, State, System};
use std::sync::Arc;

/// A rebound slower than this (X' units) ends a cascade of impacts, the rest of it summed in closed
/// form (docs/models/gas.md, "Impacts"; docs/numerics.md, "The end of a bounce cascade"): its
/// flights rise below 1e-6 of the stroke, and the sum leaves out what changes over them (spring,
/// damping: ~1e-2 of a tail that is ~1e-9 of the mass scale). Round-off would need only 1e-6;
/// 1e-3 halves the closing phase's events (34 -> 19 seat impacts a pulse at the paper set; the
/// 101-point chart 1.45 -> 0.88 ms serial, within 4.4e-10 mg of the 1e-6 chart over nine
/// parameter sets, three pressures, DOPRI5 and Euler).
pub const REST_SPEED: f64 = 1e-3;
/// Fixed-step rest rule: a rebound whose predicted flight is shorter than this many steps rests
/// (docs/numerics.md: "rebound slower than ~10 h |a|" is 20 steps of flight 2 v / |a|).
pub const REST_STEPS: f64 = 20.0;

/// Indices of the state vector.
pub mod idx {
    pub const LIFT: usize = 0;
    pub const VELOCITY: usize = 1;
    pub const CURRENT: usize = 2;
    pub const FLOW_INTEGRAL: usize = 3;
    pub const LAGGED_FORCE: usize = 4;
    pub const RAIL_PRESSURE: usize = 5;
}

/// Magnetization branch (Fig. 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Magnetization {
    /// I < I_g
    Minus,
    /// I >= I_g
    Plus,
}

/// The discrete mode of the injector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GasMode {
    pub motion: Motion,
    pub branch: Magnetization,
    /// The coil is connected to the supply.
    pub supply_on: bool,
    /// The needle has left the seat at least once.
    pub left_seat: bool,
}

/// What event slot `k` is in the current mode (cached per mode: the event functions are the
/// hottest code of a run, they must not rebuild the mode's table on every call).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    /// needle reaches the seat: X falls through 0
    Seat,
    /// needle reaches the lift stop: 1 - X falls through 0
    LiftStop,
    /// velocity reaches zero in flight: s X' falls through 0
    VelocityZero(f64),
    /// any other contact event (release from a stop, slip): computed by `Contact` from forces
    ContactForces,
    /// I crosses I_g
    Branch,
    /// the lagged force stops rising (after the pulse, on the seat)
    ForcePeak,
}

/// The needle law of the closing phase where it is linear, for the closed form of
/// [`super::closing`]: in free flight with direction s,
/// X'' + 2 zeta X' + k X = F_em(t) - g3 P + g5 - g4 s (eq. 10 after the pulse), with F_em the
/// constant remanent force (g1-)^2 (I = 0 on the "-" branch), or the decaying force of
/// `eddy_current_lag` / `current_decay` ([`ClosingDrive`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ClosingLaw {
    pub zeta: f64,
    /// k = 1 - (g1-)^2 g: the spring less the gap-dependent part of the remanent force
    /// (`gap_dependent_force`: F_em = (g1-)^2 (1 + g X); g = 0 when off, and with a drive).
    pub k: f64,
    /// c0 = (g1-)^2 - g3 P + g5: the applied force at X = 0, X' = 0 (without a drive).
    pub c0: f64,
    /// Kinetic friction (0 when friction is off).
    pub g4: f64,
    /// `lift_saturated_flow`: the lift 1 - s above which the flow area is full (None when off).
    pub saturation: Option<f64>,
    /// 1 / (1 - s) (1 when off).
    pub area_gain: f64,
    /// The coil's decaying force after the pulse (None: the constant (g1-)^2).
    pub drive: Option<ClosingDrive>,
}

/// The coil after the pulse with `eddy_current_lag` and / or `current_decay` (docs/effects.md),
/// for the closed form of [`super::closing`] (its `drive` module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ClosingDrive {
    /// 1 / tau_e (theta units): the force on the needle is the lagged state F.
    pub lag_rate: Option<f64>,
    /// 1 / tau_off (theta units): the current decays, tau_off dI/dt = -I (else I = 0).
    pub decay_rate: Option<f64>,
    /// (g1, g2) of the "-" and "+" branches (eq. 11: F_static = (g1 + g2 I)^2).
    pub branch: [(f64, f64); 2],
    pub i_g: f64,
    /// -g3 P + g5: the applied force at X = 0, X' = 0 without the coil's.
    pub c_gas: f64,
    /// F_em(I0) at p_set (eq. 17).
    pub f_release: f64,
}

/// The event slots of a free flight in the closing phase (indices for `apply_event`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct FlightSlots {
    pub seat: Option<usize>,
    pub lift_stop: Option<usize>,
    pub velocity_zero: Option<usize>,
}

/// Every event slot of the current mode in the closing phase (indices for `apply_event`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct ClosingSlots {
    pub flight: FlightSlots,
    /// Resting on a stop: the release.
    pub release: Option<usize>,
    /// Stuck: the slips upwards and downwards.
    pub slip_up: Option<usize>,
    pub slip_down: Option<usize>,
    /// The branch switch (`current_decay`).
    pub branch: Option<usize>,
    /// The lagged force's peak (`eddy_current_lag`, resting on the seat).
    pub force_peak: Option<usize>,
}

/// Coefficients of the right-hand side, computed once per model (no work per step beyond the
/// arithmetic of the equations).
#[derive(Clone, Copy, Debug)]
struct Coeffs {
    branch: [BranchGroups; 2],
    inv_theta: [f64; 2],
    two_zeta: f64,
    /// P_set = p_set / p_amb
    p_ratio: f64,
    /// g3 P_set
    g3p: f64,
    g4: f64,
    g5: f64,
    i_g: f64,
    /// F_em(I0) at p_set (the force that lifts the needle off the seat, eq. 17).
    f_release: f64,
    /// `lift_saturated_flow` is on; 1 / (1 - s)
    saturating: bool,
    area_gain: f64,
    eddy: bool,
    inv_tau_eddy: f64,
    /// R_s / R of `supply_droop`
    droop: f64,
    decay: bool,
    inv_tau_off: f64,
    gap: f64,
    rail: bool,
    /// kappa' of dPi/dtheta = -kappa' a Pi + (1 - Pi) / tau_reg
    rail_drain: f64,
    inv_tau_reg: f64,
}

/// The gas injector at one rail pressure, with effects and optional user terms.
#[derive(Clone)]
pub struct GasInjector {
    params: DimensionlessParams,
    effects: GasEffects,
    pressure: f64,
    c: Coeffs,
    contact: Contact,
    branch: Magnetization,
    supply_on: bool,
    left_seat: bool,
    /// Scheduled pulse end (theta); infinite while none is scheduled.
    pulse_end: f64,
    /// The last scheduled pulse length (theta), kept for reconstructing inputs after a run.
    pulse_length: f64,
    extra: Option<Arc<dyn GasExtraTerms + Send + Sync>>,
    /// Event slots of the current mode (see [`Slot`]); refreshed after every mode change.
    slots: [Slot; 6],
    n_slots: usize,
    /// `Contact`'s own index of each contact slot.
    contact_index: [usize; 6],
    /// The needle left its last stop by an impact rebound (moving away from it, |v| > rest speed).
    rebounding: bool,
}

impl std::fmt::Debug for GasInjector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GasInjector")
            .field("params", &self.params)
            .field("effects", &self.effects)
            .field("pressure", &self.pressure)
            .field("mode", &self.mode())
            .field("extra", &self.extra.is_some())
            .finish()
    }
}

#[inline]
fn sq(x: f64) -> f64 {
    x * x
}

impl GasInjector {
    /// The model at rail pressure `pressure` [Pa, absolute], supply on from t = 0 with no pulse end
    /// scheduled ([`GasInjector::set_pulse_end`] schedules one). Validates everything.
    pub fn new(params: &DimensionlessParams, effects: &GasEffects, pressure: f64) -> Result<Self, SolveError> {
        params.validate()?;
        effects.validate(params.xi)?;
        check_pressure(pressure, params.conditions.ambient_pressure)?;
        let p = params;
        let w = p.scales.omega_n;
        let theta_per_ms = 1e-3 * w;
        let p_ratio = pressure / p.conditions.ambient_pressure;
        let i0 = p.release_current(pressure);
        let branch = [p.minus, p.plus];
        let f_release = {
            let b = if i0 >= p.i_g { &p.plus } else { &p.minus };
            sq(b.g1 + b.g2 * i0)
        };
        // kappa [bar/mg] -> [Pa/kg]; dPi/dtheta = -kappa m_dot_full(p_set) a Pi / (p_set omega_n).
        let kappa = effects.rail_compliance * 1e5 / 1e-6;
        let c = Coeffs {
            branch,
            inv_theta: [1.0 / p.minus.theta, 1.0 / p.plus.theta],
            two_zeta: 2.0 * p.zeta,
            p_ratio,
            g3p: p.g3 * p_ratio,
            g4: p.g4,
            g5: p.g5,
            i_g: p.i_g,
            f_release,
            saturating: effects.lift_saturation > 0.0,
            area_gain: 1.0 / (1.0 - effects.lift_saturation),
            eddy: effects.tau_eddy_ms > 0.0,
            inv_tau_eddy: if effects.tau_eddy_ms > 0.0 { 1.0 / (effects.tau_eddy_ms * theta_per_ms) } else { 0.0 },
            droop: effects.source_resistance_ohm / p.scales.resistance,
            decay: effects.tau_off_ms > 0.0,
            inv_tau_off: if effects.tau_off_ms > 0.0 { 1.0 / (effects.tau_off_ms * theta_per_ms) } else { 0.0 },
            gap: effects.gap_force_gain,
            rail: effects.rail_compliance > 0.0,
            rail_drain: kappa * p.full_open_mass_flow(pressure) / (pressure * w),
            inv_tau_reg: 1.0 / (RAIL_REGULATOR_TAU_MS * theta_per_ms),
        };
        let cfg = ContactConfig {
            mass: 1.0,
            lower: Some(0.0),
            upper: Some(1.0),
            e_lower: (p.xi + effects.xi_seat_delta).max(0.0).sqrt(),
            e_upper: p.xi.sqrt(),
            friction: p.g4 > 0.0,
            rest_speed: REST_SPEED,
            rest_steps: REST_STEPS,
        };
        let mut sys = GasInjector {
            params: *p,
            effects: *effects,
            pressure,
            c,
            contact: Contact::new(cfg, Motion::Resting(Stop::Lower)),
            branch: Magnetization::Minus,
            supply_on: true,
            left_seat: false,
            pulse_end: f64::INFINITY,
            pulse_length: f64::INFINITY,
            extra: None,
            slots: [Slot::Seat; 6],
            n_slots: 0,
            contact_index: [0; 6],
            rebounding: false,
        };
        let y0 = sys.initial_state();
        let f = sys.forces(0.0, &y0);
        sys.contact.motion = Contact::initial_motion(&cfg, 0.0, 0.0, &f);
        if !matches!(sys.contact.motion, Motion::Resting(Stop::Lower)) {
            sys.left_seat = true;
        }
        sys.refresh_slots();
        Ok(sys)
    }

    /// Rebuild the event table of the current mode.
    ///
    /// A needle rebounding from an impact moves away from that stop with a speed above the rest
    /// speed; with friction on it must pass the velocity-zero event (the apex) before it can
    /// come back, so the stop it just left is not watched until then. Watching it would start
    /// from a function exactly at zero and cost a long, degenerate root search per bounce.
    fn refresh_slots(&mut self) {
        let nc = self.contact.n_events();
        let mut n = 0;
        for k in 0..nc {
            let slot = match self.contact.kind(k) {
                ContactEvent::Impact(Stop::Lower) => Slot::Seat,
                ContactEvent::Impact(Stop::Upper) => Slot::LiftStop,
                ContactEvent::VelocityZero => match self.contact.motion {
                    Motion::Free(s) => Slot::VelocityZero(s as f64),
                    _ => Slot::ContactForces,
                },
                ContactEvent::Release(_) | ContactEvent::Slip(_) => Slot::ContactForces,
            };
            let behind = match (self.contact.motion, slot) {
                (Motion::Free(1), Slot::Seat) | (Motion::Free(-1), Slot::LiftStop) => {
                    self.rebounding && self.contact.cfg.friction
                }
                _ => false,
            };
            if !behind {
                self.slots[n] = slot;
                self.contact_index[n] = k;
                n += 1;
            }
        }
        if self.branch_event_active() {
            self.slots[n] = Slot::Branch;
            n += 1;
        }
        if self.peak_event_active() {
            self.slots[n] = Slot::ForcePeak;
            n += 1;
        }
        self.n_slots = n;
    }

    /// Add user-defined slot terms (an extra needle force, coil voltage, flow-area factor).
    pub fn with_extra(mut self, extra: Arc<dyn GasExtraTerms + Send + Sync>) -> Self {
        self.extra = Some(extra);
        self
    }

    pub fn params(&self) -> &DimensionlessParams {
        &self.params
    }
    pub fn effects(&self) -> &GasEffects {
        &self.effects
    }
    /// The set rail pressure [Pa].
    pub fn pressure(&self) -> f64 {
        self.pressure
    }
    /// theta units per millisecond (omega_n * 1e-3).
    pub fn theta_per_ms(&self) -> f64 {
        1e-3 * self.params.scales.omega_n
    }
    /// I0 = i0(p_set) / (V/R) (eq. 17).
    pub fn release_current(&self) -> f64 {
        self.params.release_current(self.pressure)
    }

    /// The needle on the seat, no current, no flow, lagged force at F_static(0), rail at p_set.
    pub fn initial_state(&self) -> State<6> {
        let b = &self.c.branch[0];
        let f0 = if self.c.eddy { sq(b.g1) } else { 0.0 };
        State::<6>::from([0.0, 0.0, 0.0, 0.0, f0, 1.0])
    }

    /// Schedule the end of the pulse at theta = `t_end` (the supply is on from t = 0).
    pub fn set_pulse_end(&mut self, t_end: f64) {
        self.pulse_end = t_end;
        self.pulse_length = t_end;
    }

    pub fn mode(&self) -> GasMode {
        GasMode { motion: self.contact.motion, branch: self.branch, supply_on: self.supply_on, left_seat: self.left_seat }
    }

    /// The injected mass so far [kg] (eq. 16).
    #[inline]
    pub fn mass_kg(&self, y: &State<6>) -> f64 {
        self.params.mass_scale(self.pressure) * y[idx::FLOW_INTEGRAL]
    }

    /// The full-open mass flow at the set pressure [kg/s].
    pub fn full_open_mass_flow(&self) -> f64 {
        self.params.full_open_mass_flow(self.pressure)
    }

    /// The closing phase's needle law, when the closed form applies: after the pulse end, with
    /// a fixed rail pressure (no `rail_pressure_drop`), no user-defined terms, and a stiffness
    /// k = 1 - (g1-)^2 g of at least [`super::closing::K_MIN`]; with `eddy_current_lag` or
    /// `current_decay` (a decaying coil force) only without `gap_dependent_force` (which would
    /// make the stiffness time-varying). `supply_droop` acts only while the supply is on;
    /// `asymmetric_restitution` is in the impact rule; `lift_saturated_flow` only clips the flow
    /// integrand: all three keep it linear.
    pub(super) fn closing_law(&self) -> Option<ClosingLaw> {
        let c = &self.c;
        if self.supply_on || self.extra.is_some() || c.rail {
            return None;
        }
        let driven = c.eddy || c.decay;
        if (driven && c.gap != 0.0) || (!driven && self.branch != Magnetization::Minus) {
            return None;
        }
        let remanent = sq(c.branch[Magnetization::Minus as usize].g1);
        let k = 1.0 - remanent * c.gap;
        if !(k >= super::closing::K_MIN) {
            return None;
        }
        let drive = driven.then(|| ClosingDrive {
            lag_rate: c.eddy.then_some(c.inv_tau_eddy),
            decay_rate: c.decay.then_some(c.inv_tau_off),
            branch: [(c.branch[0].g1, c.branch[0].g2), (c.branch[1].g1, c.branch[1].g2)],
            i_g: c.i_g,
            c_gas: -c.g3p + c.g5,
            f_release: c.f_release,
        });
        Some(ClosingLaw {
            zeta: self.params.zeta,
            k,
            c0: remanent - c.g3p + c.g5,
            g4: if self.contact.cfg.friction { c.g4 } else { 0.0 },
            saturation: if c.saturating { Some(1.0 / c.area_gain) } else { None },
            area_gain: if c.saturating { c.area_gain } else { 1.0 },
            drive,
        })
    }

    /// The discrete motion of the needle (free with a direction, resting on a stop, stuck).
    pub(super) fn motion(&self) -> Motion {
        self.contact.motion
    }

    /// The magnetization branch now.
    pub(super) fn branch(&self) -> Magnetization {
        self.branch
    }

    /// The slots a free flight watches now (a stop just left by a rebound is not watched, see
    /// `refresh_slots`).
    pub(super) fn flight_slots(&self) -> FlightSlots {
        let mut out = FlightSlots::default();
        for (k, slot) in self.slots[..self.n_slots].iter().enumerate() {
            match slot {
                Slot::Seat => out.seat = Some(k),
                Slot::LiftStop => out.lift_stop = Some(k),
                Slot::VelocityZero(_) => out.velocity_zero = Some(k),
                _ => {}
            }
        }
        out
    }

    /// The branch-switch slot, when it is watched.
    pub(super) fn branch_slot(&self) -> Option<usize> {
        self.slots[..self.n_slots].iter().position(|s| *s == Slot::Branch)
    }

    /// Every slot the current mode watches (see [`ClosingSlots`]).
    pub(super) fn closing_slots(&self) -> ClosingSlots {
        let mut out = ClosingSlots { flight: self.flight_slots(), ..ClosingSlots::default() };
        for (k, slot) in self.slots[..self.n_slots].iter().enumerate() {
            match slot {
                Slot::ContactForces => match self.contact.kind(self.contact_index[k]) {
                    ContactEvent::Release(_) => out.release = Some(k),
                    ContactEvent::Slip(1) => out.slip_up = Some(k),
                    ContactEvent::Slip(_) => out.slip_down = Some(k),
                    _ => {}
                },
                Slot::Branch => out.branch = Some(k),
                Slot::ForcePeak => out.force_peak = Some(k),
                _ => {}
            }
        }
        out
    }

    /// Static magnetic force (g1 + g2 I)^2 of the current branch (eq. 10).
    #[inline]
    fn f_static(&self, i: f64) -> f64 {
        let b = &self.c.branch[self.branch as usize];
        sq(b.g1 + b.g2 * i)
    }

    /// The force on the needle from the coil: static or lagged, times the gap factor.
    #[inline]
    fn em_force(&self, y: &State<6>) -> f64 {
        let base = if self.c.eddy { y[idx::LAGGED_FORCE] } else { self.f_static(y[idx::CURRENT]) };
        base * (1.0 + self.c.gap * y[idx::LIFT])
    }

    #[inline]
    fn pressure_ratio_factor(&self, y: &State<6>) -> f64 {
        if self.c.rail {
            y[idx::RAIL_PRESSURE]
        } else {
            1.0
        }
    }

    #[inline]
    fn inputs(&self, y: &State<6>, supply_on: bool) -> GasInputs {
        GasInputs { supply_on, pressure_ratio: self.c.p_ratio * self.pressure_ratio_factor(y), em_force: self.em_force(y) }
    }

    /// Net applied force without friction (eq. 10's right-hand side minus X and damping).
    #[inline]
    fn applied(&self, t: f64, y: &State<6>) -> f64 {
        let pr = self.pressure_ratio_factor(y);
        let mut applied =
            self.em_force(y) - self.c.g3p * pr + self.c.g5 - y[idx::LIFT] - self.c.two_zeta * y[idx::VELOCITY];
        if let Some(extra) = &self.extra {
            applied += extra.needle_force(t, y, &self.inputs(y, self.supply_on));
        }
        applied
    }

    /// Forces on the needle (dimensionless, eq. 10) and its release margins.
    fn forces(&self, t: f64, y: &State<6>) -> Forces {
        let applied = self.applied(t, y);
        let pr = self.pressure_ratio_factor(y);
        let f_release = if self.c.rail { self.release_force(pr) } else { self.c.f_release };
        let g4 = self.c.g4;
        Forces {
            applied,
            kinetic: g4,
            static_bound: g4,
            // Closed-seat hold (spec): both the static EM force must reach F_em(I0) and the
            // free-flight net force must beat friction.
            release_lower: (self.em_force(y) - f_release).min(applied - g4),
            release_upper: -applied - g4,
        }
    }

    /// F_em(I0) at the sagging rail pressure Pi p_set (`rail_pressure_drop`).
    fn release_force(&self, pr: f64) -> f64 {
        let p = &self.params;
        let i0 = p.release_current(self.pressure * pr);
        let b = if i0 >= p.i_g { &p.plus } else { &p.minus };
        sq(b.g1 + b.g2 * i0)
    }

    /// The flow-area factor a(X) = X (eq. 16), or min(1, X / (1 - s)) with `lift_saturated_flow`.
    /// Not clamped to [0, 1]: a step that overshoots a stop is cut back at the impact, and the
    /// state there comes from the step's interpolant, which is only accurate if the integrand is
    /// smooth across the stop (a clamp puts a kink there that costs ~1e-4 mg per impact at
    /// rtol 1e-8). Every recorded state has X in [0, 1], so recorded flows are >= 0.
    #[inline]
    fn area(&self, t: f64, y: &State<6>, supply_on: bool) -> f64 {
        let x = y[idx::LIFT];
        let a = if self.c.saturating { (x * self.c.area_gain).min(1.0) } else { x };
        match &self.extra {
            Some(extra) => a * extra.flow_area_factor(t, y, &self.inputs(y, supply_on)).max(0.0),
            None => a,
        }
    }

    /// d a / d X at the seat, times Pi: the flow per unit lift of a needle just off the seat
    /// (a(X) = X or X / (1 - s) there, times a user-defined factor).
    fn area_slope(&self, t: f64, y: &State<6>) -> f64 {
        let gain = if self.c.saturating { self.c.area_gain } else { 1.0 };
        let factor = match &self.extra {
            Some(extra) => extra.flow_area_factor(t, y, &self.inputs(y, self.supply_on)).max(0.0),
            None => 1.0,
        };
        gain * factor * self.pressure_ratio_factor(y)
    }

    /// After a reset that changed the forces (branch switch, pulse end), put the body in the mode
    /// the new forces demand: an event function that already has the "wrong" sign would never
    /// see its crossing.
    fn settle(&mut self, t: f64, y: &State<6>) {
        if y[idx::VELOCITY] != 0.0 {
            return;
        }
        self.rebounding = false;
        let f = self.forces(t, y);
        let before = self.contact.motion;
        self.contact.motion = match before {
            Motion::Resting(Stop::Lower) if f.release_lower > 0.0 => Motion::Free(1),
            Motion::Resting(Stop::Upper) if f.release_upper > 0.0 => Motion::Free(-1),
            Motion::Resting(s) => Motion::Resting(s),
            Motion::Stuck => self.contact.after_zero_velocity(&f),
            Motion::Free(_) => Contact::initial_motion(&self.contact.cfg, y[idx::LIFT], 0.0, &f),
        };
        if before == Motion::Resting(Stop::Lower) && self.contact.motion != before {
            self.left_seat = true;
        }
    }

    /// After the pulse, resting on the seat: can the drive still grow and lift the needle again?
    /// Only a lagged force still rising towards F_static(I) can, and only if F_static(I) itself
    /// (which no longer grows once the supply is off) exceeds the force that lifts the needle,
    /// F_em(I0) (which no longer falls: the rail pressure only recovers while the seat is shut).
    /// At the lagged force's peak (the `ForcePeak` event) F has reached F_static(I): that event
    /// stops the run itself (see `apply_event`).
    fn can_stop(&self, y: &State<6>) -> bool {
        if !self.c.eddy {
            return true;
        }
        let target = self.f_static(y[idx::CURRENT]);
        let f_release =
            if self.c.rail { self.release_force(y[idx::RAIL_PRESSURE]) } else { self.c.f_release };
        y[idx::LAGGED_FORCE] >= target || target <= f_release
    }

    fn closed_for_good(&self, y: &State<6>) -> bool {
        !self.supply_on && self.contact.motion == Motion::Resting(Stop::Lower) && self.can_stop(y)
    }

    /// Is the branch-switch event active (can I cross I_g)?
    #[inline]
    fn branch_event_active(&self) -> bool {
        self.supply_on || self.c.decay
    }

    /// Is the "lagged force at its peak" event active (see `can_stop`)?
    #[inline]
    fn peak_event_active(&self) -> bool {
        !self.supply_on && self.c.eddy && self.contact.motion == Motion::Resting(Stop::Lower)
    }

    /// Apply the pulse-end reset now (the supply disconnects): I = 0 at once (paper: "instantaneous
    /// drop") unless `current_decay`; stops when the needle rests on the seat.
    pub fn end_pulse(&mut self, t: f64, y: &mut State<6>) -> EventOutcome {
        self.supply_on = false;
        self.pulse_end = f64::INFINITY;
        self.pulse_length = self.pulse_length.min(t);
        if !self.c.decay {
            y[idx::CURRENT] = 0.0;
            self.branch = Magnetization::Minus;
        }
        self.settle(t, y);
        self.refresh_slots();
        if self.closed_for_good(y) {
            EventOutcome::stop("pulse_end")
        } else {
            EventOutcome::go("pulse_end")
        }
    }

    /// Apply contact event `k` (an impact, rest, release, stick or slip) with the forces of the
    /// needle at rest (what holds it on a stop or in the guide).
    fn apply_contact(&mut self, k: usize, t: f64, y: &mut State<6>, ctx: &EventCtx) -> &'static str {
        let mut at_rest = *y;
        at_rest[idx::VELOCITY] = 0.0;
        if let ContactEvent::Impact(stop) = self.contact.kind(k) {
            at_rest[idx::LIFT] = if stop == Stop::Lower { 0.0 } else { 1.0 };
        }
        let f = self.forces(t, &at_rest);
        let (mut x, mut v) = (y[idx::LIFT], y[idx::VELOCITY]);
        let raw = self.contact.apply(k, &mut x, &mut v, &f, ctx);
        y[idx::LIFT] = x;
        y[idx::VELOCITY] = v;
        if let Some(c) = self.contact.cascade.filter(|c| c.stop == Stop::Lower) {
            // The needle rests on the seat from the impact that begins an unresolved cascade; the
            // flow of its remaining bounces (eq. 16: a(X) = X, or X / (1 - s), times Pi) is their
            // excursion from the seat (docs/numerics.md, "Contact mechanics"). On the lift stop
            // the rest overstates the flow by at most the excursion (a(X) <= a(1) = 1); it is not
            // taken back, so that the mass never decreases.
            y[idx::FLOW_INTEGRAL] += self.area_slope(t, y) * c.excursion;
        }
        self.rebounding = matches!(raw, "impact_lower" | "impact_upper");
        match raw {
            "impact_lower" => "impact_seat",
            "impact_upper" => "impact_stop",
            "rest_lower" => "rest_seat",
            "rest_upper" => "rest_stop",
            "release_lower" => {
                self.left_seat = true;
                "release_seat"
            }
            "release_upper" => "release_stop",
            other => other,
        }
    }

    /// One recorded sample in SI.
    pub fn sample(&self, t: f64, y: &State<6>) -> super::output::Sample {
        let p = &self.params;
        let w = p.scales.omega_n;
        let supply_on = t < self.pulse_length;
        let pr = self.pressure_ratio_factor(y);
        super::output::Sample {
            t_s: t / w,
            lift: y[idx::LIFT],
            lift_m: y[idx::LIFT] * p.scales.x_max,
            velocity_m_s: y[idx::VELOCITY] * p.scales.x_max * w,
            current_a: y[idx::CURRENT] * p.current_scale(),
            mass_flow_kg_s: self.full_open_mass_flow() * self.area(t, y, supply_on) * pr,
            mass_kg: self.mass_kg(y),
            pressure_pa: self.pressure * pr,
        }
    }
}

impl System<6> for GasInjector {
    /// The fastest linear decays (theta units): the coil current's (eq. 13 with `supply_droop`:
    /// (1 + R_s / R) / Theta on the faster branch), the eddy-current lag's, the current decay's
    /// and the rail's drain and regulator (`rail_pressure_drop`, at full opening).
    fn fastest_rate(&self) -> Option<f64> {
        let c = &self.c;
        let mut rate = (1.0 + c.droop) * c.inv_theta[0].max(c.inv_theta[1]);
        if c.eddy {
            rate = rate.max(c.inv_tau_eddy);
        }
        if c.decay {
            rate = rate.max(c.inv_tau_off);
        }
        if c.rail {
            rate = rate.max(c.rail_drain * c.area_gain + c.inv_tau_reg);
        }
        Some(rate)
    }

    #[inline(always)]
    fn rhs(&self, t: f64, y: &State<6>) -> State<6> {
        let c = &self.c;
        let v = y[idx::VELOCITY];
        let i = y[idx::CURRENT];
        let pr = self.pressure_ratio_factor(y);
        let mut dy = State::<6>::zeros();
        // Needle (eq. 10); resting or stuck: no motion.
        if let Motion::Free(_) = self.contact.motion {
            let applied = self.applied(t, y);
            dy[idx::LIFT] = v;
            // Karnopp at release and reversal: crate::hybrid::contact::Contact::acceleration.
            let f = Forces { applied, kinetic: c.g4, static_bound: c.g4, ..Forces::default() };
            dy[idx::VELOCITY] = self.contact.acceleration(&f, y[idx::LIFT], v);
        }
        // Coil (eq. 13 with `supply_droop`; `current_decay` after the pulse).
        let b = self.branch as usize;
        if self.supply_on {
            let g = &c.branch[b];
            let mut drive = 1.0 - c.droop * i;
            if let Some(extra) = &self.extra {
                drive += extra.coil_voltage(t, y, &self.inputs(y, true));
            }
            dy[idx::CURRENT] = (drive - i - (g.l1 + g.l2 * i) * v) * c.inv_theta[b];
        } else if c.decay {
            dy[idx::CURRENT] = -i * c.inv_tau_off;
        }
        // Flow (eqs. 15-16): dQ/dtheta = a(X) Pi.
        let a = self.area(t, y, self.supply_on);
        dy[idx::FLOW_INTEGRAL] = a * pr;
        if c.eddy {
            dy[idx::LAGGED_FORCE] = (self.f_static(i) - y[idx::LAGGED_FORCE]) * c.inv_tau_eddy;
        }
        if c.rail {
            dy[idx::RAIL_PRESSURE] = -c.rail_drain * a * pr + (1.0 - pr) * c.inv_tau_reg;
        }
        dy
    }

    #[inline]
    fn n_events(&self) -> usize {
        self.n_slots
    }

    // Called for every active slot at every sample of every step: inlined into the driver.
    #[inline(always)]
    fn event(&self, k: usize, t: f64, y: &State<6>) -> (f64, Direction) {
        match self.slots[k] {
            Slot::Seat => (y[idx::LIFT], Direction::Falling),
            Slot::LiftStop => (1.0 - y[idx::LIFT], Direction::Falling),
            Slot::VelocityZero(s) => (s * y[idx::VELOCITY], Direction::Falling),
            Slot::ContactForces => {
                self.contact.event(self.contact_index[k], y[idx::LIFT], y[idx::VELOCITY], &self.forces(t, y))
            }
            Slot::Branch => {
                let g = y[idx::CURRENT] - self.c.i_g;
                match self.branch {
                    Magnetization::Minus => (g, Direction::Rising),
                    Magnetization::Plus => (g, Direction::Falling),
                }
            }
            // The lagged force stops rising: F_static(I) - F falls through 0.
            Slot::ForcePeak => (self.f_static(y[idx::CURRENT]) - y[idx::LAGGED_FORCE], Direction::Falling),
        }
    }

    fn apply_event(&mut self, k: usize, t: f64, y: &mut State<6>, ctx: &EventCtx) -> EventOutcome {
        let peaked = self.slots[k] == Slot::ForcePeak;
        let label = match self.slots[k] {
            Slot::Branch => {
                let label = match self.branch {
                    Magnetization::Minus => {
                        self.branch = Magnetization::Plus;
                        "branch_plus"
                    }
                    Magnetization::Plus => {
                        self.branch = Magnetization::Minus;
                        "branch_minus"
                    }
                };
                self.settle(t, y);
                label
            }
            Slot::ForcePeak => "force_peak",
            _ => self.apply_contact(self.contact_index[k], t, y, ctx),
        };
        self.refresh_slots();
        // After the pulse, resting on the seat with nothing left to lift it: the injection is over.
        // At the force peak (only watched then) the lagged force has stopped rising: F = F_static(I)
        // at the crossing, so `can_stop` holds there (its root lies on the pre-crossing side,
        // where F still falls short of F_static(I) by the event tolerance).
        if peaked || self.closed_for_good(y) {
            EventOutcome::stop(label)
        } else {
            EventOutcome::go(label)
        }
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        if self.supply_on && self.pulse_end.is_finite() && self.pulse_end > t {
            Some(self.pulse_end)
        } else {
            None
        }
    }

    fn apply_time_event(&mut self, t: f64, y: &mut State<6>, _ctx: &EventCtx) -> EventOutcome {
        if self.supply_on && self.pulse_end.is_finite() && t >= self.pulse_end {
            return self.end_pulse(t, y);
        }
        EventOutcome::go("time")
    }
}

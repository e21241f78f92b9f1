//! The needle-free jet injector as a hybrid system (paper 000, docs/models/jet.md).
//!
//! ```text
//! L I'      = V(t) - R I - Bl(y1) y1'  [- u_semi]                   coil circuit (sec. II)
//! m_c y1''  = F - D_C y1' - F_tip(d)                                eq. 1, F = Bl(y1) I
//! m_p y2''  = -D_P y2' + F_tip(d) - F_fr - P A_p                    eq. 2
//! P'        = [(B_af + P) y2' - B_af Q / A_p] / (L_f - y2)           eq. 7, Q = A_o v_jet
//! v_jet     = sqrt(2 P / rho)                                       eq. 8 (see orifice.rs)
//! V_del'    = Q
//! ```
//!
//! with the tip compression d = y1 + L_p - y2 (the spring K_p of rest length L_p between coil and
//! tip, acting in tension too), F_tip = K_p d, friction eqs. 3-5 ([`super::friction`]) and the
//! effects of [`super::effects`]. eq. 7's denominator is the fluid column L_f - y2 (the paper's
//! "L_p" there is read as L_f, spec).
//!
//! Discrete mode: the drive-voltage piece (switched at time events, see [`super::drive`]); for
//! exact stick-slip, the tip's [`Contact`] mode; for the regularised friction, creep (the tip on
//! its slow manifold inside a stiff band of eq. 5, [`super::creep`]; events `creep_enter`,
//! `creep_exit`).
//!
//! **P >= 0 (event + exact hold).** The orifice flows only while P > 0 (no square root of a
//! negative pressure). When P falls to zero (the piston retracts after the pulse) the event
//! `pressure_zero` fires at the located root and sets P = 0; from then on, while P <= 0, the
//! right-hand side holds P by dP/dt = max(B_af y2', 0) / (L_f - y2): exactly 0 while the tip
//! retracts or rests (so P stays exactly 0, no negative pressure, no chattering), and eq. 7 itself
//! (which is B_af y2' / (L_f - y2) at P = 0) as soon as the tip advances, so compression restarts
//! continuously. The fluid is taken to follow the retracting tip at zero pressure (no gap model);
//! the volume it takes up then is the `refill` term of the volume balance.
//!
//! **Ampoule empty.** If the tip comes within 1 % of L_f of the orifice, the run stops
//! (`ampoule_empty`): eq. 7 is singular at y2 = L_f.

use super::drive::Drive;
use super::creep::{Band, QuasiSteady};
use super::effects::{self, ExtraTerms, JetExtraTerms};
use super::friction::{self, FrictionModel};
use super::orifice;
use super::params::JetParams;
use super::state::{self, JetState, JetVars, JET_N, PRESSURE, TIP_POS, TIP_VEL};
use crate::hybrid::contact::{Contact, ContactConfig, Forces, Motion};
use crate::error::SolveError;
use crate::hybrid::system::{Direction, EventCtx, EventOutcome, System};
use std::sync::Arc;

/// The run stops when the fluid column is shorter than this fraction of L_f.
pub const MIN_COLUMN_FRACTION: f64 = 0.01;

/// Event labels of the creep mode ([`super::creep`]).
pub const CREEP_ENTER: &str = "creep_enter";
pub const CREEP_EXIT: &str = "creep_exit";

/// A shared user-defined term (see [`JetExtraTerms`]).
pub type SharedExtra = Arc<dyn JetExtraTerms + Send + Sync>;

/// Every intermediate quantity of the right-hand side at one state (SI).
#[derive(Clone, Copy, Debug)]
pub struct JetTerms {
    pub x: JetVars,
    /// Drive voltage V(t) (V).
    pub volts: f64,
    pub extra: ExtraTerms,
    /// Bl(y1) (N/A).
    pub bl: f64,
    /// dI/dt of the coil circuit (A/s).
    pub current_rate: f64,
    /// Motor force on the coil: Bl I, or the lagged force with `eddy_current_lag` (N).
    pub motor_force: f64,
    /// Tip compression d (m) and spring force F_tip(d) (N).
    pub compression: f64,
    pub tip_force: f64,
    /// Coulomb force F_C (eq. 4) (N).
    pub coulomb: f64,
    /// Net force on the tip without friction (N): F_tip - D_P y2' - P A_p + extra.
    pub tip_applied: f64,
    /// max(P, 0) (Pa), jet speed (m/s) and orifice flow (m^3/s).
    pub pressure: f64,
    pub jet_speed: f64,
    pub flow: f64,
    /// Semi-inductance ladder voltage (V) and its currents' derivatives (A/s).
    pub semi_voltage: f64,
    pub semi_rates: [f64; 2],
}

/// The jet injector: parameters, drive, friction law, optional user terms, and its mode.
#[derive(Clone)]
pub struct JetInjector {
    params: JetParams,
    drive: Drive,
    friction: FrictionModel,
    extra: Option<SharedExtra>,
    piece: usize,
    contact: Contact,
    /// The tip creeps on its slow manifold ([`super::creep`]).
    creeping: bool,
    band: Band,
}

impl std::fmt::Debug for JetInjector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JetInjector")
            .field("params", &self.params)
            .field("drive", &self.drive)
            .field("friction", &self.friction)
            .field("extra", &self.extra.as_ref().map(|_| "user terms"))
            .finish()
    }
}

impl JetInjector {
    /// A model with validated parameters. Exact stick-slip needs a positive static bound at
    /// P = 0 (preload_force_N > 0): with none, the tip could never be judged stuck or slipping.
    pub fn new(params: JetParams, drive: Drive, friction: FrictionModel) -> Result<Self, SolveError> {
        params.validate()?;
        if friction == FrictionModel::StickSlip && params.preload_force_N <= 0.0 {
            return Err(SolveError::InvalidInput(format!(
                "preload_force_N (F_P, N) = {} with friction 'stick-slip': the static friction bound \
                 F_P C_BF must be > 0; allowed: preload_force_N > 0, or friction 'regularized'",
                params.preload_force_N
            )));
        }
        let cfg = ContactConfig {
            mass: params.piston_mass_kg,
            lower: None,
            upper: None,
            e_lower: 0.0,
            e_upper: 0.0,
            friction: true,
            rest_speed: 0.0,
            rest_steps: 0.0,
        };
        let mut m =
            JetInjector { params, drive, friction, extra: None, piece: 0, contact: Contact::new(cfg, Motion::Stuck), creeping: false, band: Band::new(&params) };
        m.start(0.0);
        Ok(m)
    }

    /// The paper's default set, a 304 V / 25 ms step, regularised friction.
    pub fn paper_default() -> Result<Self, SolveError> {
        Self::new(JetParams::default(), Drive::step(304.0, 0.025)?, FrictionModel::Regularized)
    }

    /// Add user-defined slot terms.
    pub fn with_extra(mut self, extra: SharedExtra) -> Self {
        self.extra = Some(extra);
        self.start(0.0);
        self
    }

    pub fn params(&self) -> &JetParams {
        &self.params
    }
    pub fn drive(&self) -> &Drive {
        &self.drive
    }
    pub fn friction(&self) -> FrictionModel {
        self.friction
    }

    /// The same model with another drive.
    pub fn with_drive(mut self, drive: Drive) -> Self {
        self.drive = drive;
        self.start(0.0);
        self
    }

    /// Reset the mode for a run starting at `t0` from rest and return the initial state:
    /// everything zero (spring relaxed, y1(0) = y2(0) - L_p; no pressure, no current).
    pub fn start(&mut self, t0: f64) -> JetState {
        let y0 = JetState::zeros();
        self.piece = self.drive.piece_at(t0);
        let terms = self.terms(t0, &y0, self.drive.voltage_on(self.piece, t0));
        let forces = self.contact_forces(&terms, 0.0);
        self.contact.motion = Contact::initial_motion(&self.contact.cfg, 0.0, 0.0, &forces);
        self.creeping = self.creep_enabled() && self.band.at(&self.params, &terms.x).entry(&self.params, 0.0) < 0.0;
        y0
    }

    /// The tip's contact mode (stick-slip friction).
    pub fn tip_motion(&self) -> Motion {
        self.contact.motion
    }

    /// Does the creep reduction apply ([`super::creep`])? For the regularised friction without a
    /// user term on the piston (whose time derivative the reduction would need).
    pub fn creep_enabled(&self) -> bool {
        self.friction == FrictionModel::Regularized && self.extra.as_ref().is_none_or(|x| !x.acts_on_piston())
    }

    /// Is the tip creeping on its slow manifold now?
    pub fn is_creeping(&self) -> bool {
        self.creeping
    }

    /// All intermediate quantities at (t, y) for drive voltage `volts`.
    #[inline]
    pub fn terms(&self, t: f64, y: &JetState, volts: f64) -> JetTerms {
        let p = &self.params;
        let x = JetVars::from_state(y);
        let extra = match &self.extra {
            Some(e) => e.terms(t, &x, volts),
            None => ExtraTerms::default(),
        };
        let bl = effects::force_constant(p, x.coil_pos_m);
        let (semi_voltage, semi_rates) = effects::semi_inductance(p, &x);
        let current_rate = (volts + extra.coil_voltage_v
            - p.coil_resistance_ohm * x.current_a
            - bl * x.coil_vel_m_s
            - semi_voltage)
            / p.coil_inductance_H;
        let motor_force = effects::eddy_force(p, &x, bl, current_rate);
        let compression = x.tip_compression_m();
        let tip_force = effects::tip_force(p, compression);
        let pressure = x.pressure_pos();
        let coulomb = friction::coulomb_force(p, pressure);
        let tip_applied =
            tip_force - p.piston_damping_N_s_m * x.tip_vel_m_s - pressure * p.piston_area_m2 + extra.piston_force_n;
        let jet_speed = orifice::jet_speed(p, pressure);
        let flow = effects::flow_area(p, pressure) * jet_speed * extra.flow_area_factor.max(0.0);
        JetTerms {
            x,
            volts,
            extra,
            bl,
            current_rate,
            motor_force,
            compression,
            tip_force,
            coulomb,
            tip_applied,
            pressure,
            jet_speed,
            flow,
            semi_voltage,
            semi_rates,
        }
    }

    /// Terms at (t, y) with the drive voltage V(t) itself (right-continuous at breakpoints).
    pub fn terms_at(&self, t: f64, y: &JetState) -> JetTerms {
        self.terms(t, y, self.drive.voltage(t))
    }

    /// Contact forces on the tip at tip speed `v`.
    #[inline]
    fn contact_forces(&self, e: &JetTerms, v: f64) -> Forces {
        let p = &self.params;
        Forces::new(e.tip_applied, friction::stribeck_magnitude(p, e.coulomb, v), friction::static_bound(p, e.coulomb))
    }

    /// The friction force on the tip (N, positive opposes forward motion), judged from the state
    /// alone: eq. 3/5 for the regularised law; for stick-slip the kinetic force against the
    /// motion, or at v = 0 the force that holds the tip (|applied| <= static bound) or the
    /// breakaway force against a tip that is just slipping.
    pub fn friction_force(&self, e: &JetTerms) -> f64 {
        let p = &self.params;
        let v = e.x.tip_vel_m_s;
        match self.friction {
            FrictionModel::Regularized | FrictionModel::RegularizedFull => friction::regularized_friction(p, e.coulomb, v),
            FrictionModel::StickSlip => {
                if v != 0.0 {
                    v.signum() * friction::stribeck_magnitude(p, e.coulomb, v)
                } else if e.tip_applied.abs() <= friction::static_bound(p, e.coulomb) {
                    e.tip_applied
                } else {
                    e.tip_applied.signum() * friction::stribeck_magnitude(p, e.coulomb, 0.0)
                }
            }
        }
    }

    /// Tip acceleration under exact stick-slip (m/s^2); breakaway follows Karnopp's rule in
    /// [`Contact::acceleration`](crate::hybrid::contact::Contact::acceleration).
    #[inline]
    fn stick_slip_acceleration(&self, e: &JetTerms) -> f64 {
        let v = e.x.tip_vel_m_s;
        self.contact.acceleration(&self.contact_forces(e, v), e.x.tip_pos_m, v)
    }

    /// The quasi-steady tip velocity v_qs = F_rest / c at state `y` (m/s, creep.rs).
    fn creep_velocity(&self, y: &JetState) -> f64 {
        self.band.at(&self.params, &JetVars::from_state(y)).velocity()
    }

    /// The fluid column L_f - y2 (m), bounded below so trial stages never divide by ~0.
    #[inline]
    fn column(&self, tip_pos_m: f64) -> f64 {
        let lf = self.params.fluid_length_m;
        (lf - tip_pos_m).max(0.1 * MIN_COLUMN_FRACTION * lf)
    }

    /// dP/dt (Pa/s): eq. 7 while P > 0 or while it would raise P; 0 (hold) at P <= 0 otherwise.
    #[inline]
    fn pressure_rate(&self, e: &JetTerms) -> f64 {
        let p = &self.params;
        let b = p.bulk_modulus_Pa;
        let num = (b + e.pressure) * e.x.tip_vel_m_s - b * e.flow / p.piston_area_m2;
        if e.x.pressure_pa > 0.0 || num > 0.0 {
            num / self.column(e.x.tip_pos_m)
        } else {
            0.0
        }
    }
}

impl System<JET_N> for JetInjector {
    fn rhs(&self, t: f64, y: &JetState) -> JetState {
        let p = &self.params;
        let mut e = self.terms(t, y, self.drive.voltage_on(self.piece, t));
        // Creep: the tip moves at v_qs (creep.rs), whatever the velocity state holds.
        let creep: Option<QuasiSteady> = self.creeping.then(|| self.band.at(p, &e.x));
        if let Some(q) = creep {
            let v = q.velocity();
            e.tip_applied -= p.piston_damping_N_s_m * (v - e.x.tip_vel_m_s);
            e.x.tip_vel_m_s = v;
        }
        let x = &e.x;
        let a1 = (e.motor_force + e.extra.coil_force_n - p.coil_damping_N_s_m * x.coil_vel_m_s - e.tip_force)
            / p.coil_mass_kg;
        let dp = self.pressure_rate(&e);
        let a2 = match (creep, self.friction) {
            (Some(q), _) => q.velocity_rate(p, &e, dp),
            (None, FrictionModel::StickSlip) => self.stick_slip_acceleration(&e),
            (None, _) => {
                (e.tip_applied - friction::regularized_friction(p, e.coulomb, x.tip_vel_m_s)) / p.piston_mass_kg
            }
        };
        let df = if effects::eddy_lag_is_a_state(p) {
            (e.bl * x.current_a - x.eddy_force_n) / effects::eddy_tau_s(p)
        } else {
            0.0
        };
        state::derivative_to_state([
            e.current_rate,
            x.coil_vel_m_s,
            a1,
            x.tip_vel_m_s,
            a2,
            dp,
            e.flow,
            df,
            e.semi_rates[0],
            e.semi_rates[1],
        ])
    }

    fn n_events(&self) -> usize {
        2 + match self.friction {
            FrictionModel::Regularized => self.creep_enabled() as usize,
            FrictionModel::RegularizedFull => 0,
            FrictionModel::StickSlip => self.contact.n_events(),
        }
    }

    fn event(&self, k: usize, t: f64, y: &JetState) -> (f64, Direction) {
        match k {
            0 => (y[PRESSURE], Direction::Falling),
            1 => {
                let lf = self.params.fluid_length_m;
                let column_m = lf - y[TIP_POS] * state::SCALE[TIP_POS];
                (column_m / lf - MIN_COLUMN_FRACTION, Direction::Falling)
            }
            _ if self.friction == FrictionModel::Regularized => {
                let x = JetVars::from_state(y);
                let q = self.band.at(&self.params, &x);
                if self.creeping {
                    (q.exit(&self.params), Direction::Rising)
                } else {
                    (q.entry(&self.params, x.tip_vel_m_s), Direction::Falling)
                }
            }
            _ => {
                let e = self.terms(t, y, self.drive.voltage_on(self.piece, t));
                let f = self.contact_forces(&e, e.x.tip_vel_m_s);
                self.contact.event(k - 2, e.x.tip_pos_m, e.x.tip_vel_m_s, &f)
            }
        }
    }

    fn apply_event(&mut self, k: usize, t: f64, y: &mut JetState, ctx: &EventCtx) -> EventOutcome {
        match k {
            0 => {
                y[PRESSURE] = 0.0;
                if self.creeping {
                    y[TIP_VEL] = self.creep_velocity(y); // v_qs at the reset pressure
                }
                EventOutcome::go("pressure_zero")
            }
            1 => EventOutcome::stop("ampoule_empty"),
            _ if self.friction == FrictionModel::Regularized => {
                // Entering: skip the fast transient onto the slow manifold (its error is
                // O(m_p / c), creep.rs). Leaving: v_qs is the state's velocity up to the
                // integration error; start the full band exactly from it.
                y[TIP_VEL] = self.creep_velocity(y);
                self.creeping = !self.creeping;
                EventOutcome::go(if self.creeping { CREEP_ENTER } else { CREEP_EXIT })
            }
            _ => {
                // Forces at the event state with the tip at rest (contact.rs contract).
                let mut at_rest = *y;
                at_rest[TIP_VEL] = 0.0;
                let e = self.terms(t, &at_rest, self.drive.voltage_on(self.piece, t));
                let f = self.contact_forces(&e, 0.0);
                let mut pos = e.x.tip_pos_m;
                let mut vel = y[TIP_VEL];
                let label = self.contact.apply(k - 2, &mut pos, &mut vel, &f, ctx);
                y[TIP_POS] = pos / state::SCALE[TIP_POS];
                y[TIP_VEL] = vel;
                EventOutcome::go(label)
            }
        }
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        self.drive.next_breakpoint(t)
    }

    fn apply_time_event(&mut self, t: f64, _y: &mut JetState, _ctx: &EventCtx) -> EventOutcome {
        self.piece = self.drive.piece_at(t);
        EventOutcome::go(self.drive.breakpoint_label(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::jet::state::{CURRENT, DELIVERED, EDDY_FORCE, SEMI_1};

    #[test]
    fn rest_is_an_equilibrium_without_voltage() {
        for fr in [FrictionModel::Regularized, FrictionModel::RegularizedFull, FrictionModel::StickSlip] {
            let mut m = JetInjector::new(JetParams::default(), Drive::zero(), fr).unwrap();
            let y0 = m.start(0.0);
            assert_eq!(m.rhs(0.0, &y0), JetState::zeros());
        }
    }

    #[test]
    fn step_drives_current_only_at_first() {
        let m = JetInjector::paper_default().unwrap();
        let d = m.rhs(0.0, &JetState::zeros());
        assert!((d[CURRENT] - 304.0 / 8.4e-3).abs() < 1e-6);
        for i in 1..JET_N {
            assert_eq!(d[i], 0.0, "component {i}");
        }
    }

    #[test]
    fn pressure_is_held_at_zero_while_the_tip_retracts() {
        // The full band: the tip velocity is the state's (a creeping tip moves at v_qs instead).
        let m = JetInjector::new(JetParams::default(), Drive::step(304.0, 0.025).unwrap(), FrictionModel::RegularizedFull)
            .unwrap();
        let mut y = JetState::zeros();
        y[TIP_VEL] = -0.2;
        assert_eq!(m.rhs(0.0, &y)[PRESSURE], 0.0);
        y[PRESSURE] = -1e-9; // a trial stage just past zero
        assert_eq!(m.rhs(0.0, &y)[PRESSURE], 0.0);
        assert_eq!(m.rhs(0.0, &y)[DELIVERED], 0.0);
        y[TIP_VEL] = 0.2; // advancing: compression restarts with eq. 7 at P = 0
        let dp = m.rhs(0.0, &y)[PRESSURE] * state::SCALE[PRESSURE];
        assert!((dp - 6.4e8 * 0.2 / 0.035).abs() < 1e-3 * dp);
    }

    #[test]
    fn effect_states_move_only_when_their_effect_is_on() {
        let mut y = JetState::zeros();
        y[CURRENT] = 10.0;
        let base = JetInjector::paper_default().unwrap();
        let d = base.rhs(0.001, &y);
        assert_eq!((d[EDDY_FORCE], d[SEMI_1], d[SEMI_1 + 1]), (0.0, 0.0, 0.0));
        let p = JetParams { tau_eddy_ms: 0.5, semi_inductance_K: 0.05, ..JetParams::default() };
        let on = JetInjector::new(p, Drive::step(304.0, 0.025).unwrap(), FrictionModel::Regularized).unwrap();
        let d = on.rhs(0.001, &y);
        assert!((d[EDDY_FORCE] - 8.98 * 10.0 / 5e-4).abs() < 1e-6);
        assert!(d[SEMI_1] > 0.0 && d[SEMI_1 + 1] > d[SEMI_1]);
    }

    #[test]
    fn stick_slip_needs_a_preload() {
        let p = JetParams { preload_force_N: 0.0, ..JetParams::default() };
        let err = JetInjector::new(p, Drive::zero(), FrictionModel::StickSlip).unwrap_err();
        assert!(matches!(err, SolveError::InvalidInput(m) if m.contains("preload_force_N")));
        assert!(JetInjector::new(p, Drive::zero(), FrictionModel::Regularized).is_ok());
    }
}

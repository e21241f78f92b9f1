//! Energy bookkeeping of a shot: every power of the model integrated along the run, and the
//! stored energies at its ends, so that the balance can be checked.
//!
//! Method: an [`Observer`] that integrates each power with 5-point Gauss-Legendre quadrature on
//! every accepted step's interpolant (the solution itself is untouched: no extra states). The
//! quadrature is exact for the degree-4 DOPRI5 interpolant's products, so the residual of the
//! balance measures the integration error and shrinks with the tolerance.
//!
//! The balance (derived from the model's equations; extra user terms count as input):
//!
//! ```text
//! int V I + int (V_x I + F_xc y1' + F_xp y2')                     electrical + extra input
//!   = int R I^2 + int sum R_k (I - i_k)^2                          resistive, semi-inductance
//!   + int (Bl I - F) y1'                                           eddy lag (0 when off)
//!   + int D_C y1'^2 + int D_P y2'^2 + int F_fr y2'                  damping, friction
//!   + int B_af Q ln(1 + P / B_af)                                  energy carried by the jet
//!   + Delta[ L I^2/2 + sum L_k i_k^2/2 + m_c y1'^2/2 + m_p y2'^2/2 + E_tip(d) + E_fluid ]
//!   - (jumps of the stored energy at resets) - (creep inertia)
//! ```
//!
//! Creep inertia: while the tip creeps on its slow manifold (creep.rs) its force balance drops
//! m_p v', so the forces do no work on the kinetic energy m_p v^2 / 2 that it still carries;
//! its change over creep intervals (at most ~m_p v_e^2 / 2 each, the reduction's O(m_p / c)
//! error) is reported on its own and closes the balance.
//!
//! Fluid: eq. 7 is exact mass conservation for a liquid of density rho0 (1 + P / B_af)
//! (tangent modulus B_af + P) with Q the outflow counted at the reference density. Its
//! compression energy is E_fluid = B_af V_f [(1 + u) ln(1 + u) - u], u = P / B_af,
//! V_f = A_p (L_f - y2), and the jet carries the enthalpy B_af Q ln(1 + P / B_af) per second.
//! Eq. 8's jet kinetic-energy flux P Q (= rho Q v_jet^2 / 2) exceeds that by ~P^2 Q / (2 B_af),
//! 1.3 % at 16 MPa: eq. 8 is incompressible Bernoulli while eq. 7 is compressible. Both are
//! reported; the balance closes with the enthalpy.

use super::effects;
use super::model::{JetInjector, JetTerms, CREEP_ENTER, CREEP_EXIT};
use super::params::JetParams;
use super::quadrature::GL5;
use super::state::{JetState, TIP_VEL};
use crate::hybrid::system::{Observer, State};

/// Integrated energies of a shot (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyBudget {
    /// int V I dt at the coil terminals.
    pub electrical_input: f64,
    /// Work of the user-defined extra terms (voltage, coil force, piston force).
    pub extra_input: f64,
    pub resistive_loss: f64,
    pub semi_inductance_loss: f64,
    /// int (Bl I - F) y1' dt: the electromechanical mismatch of `eddy_current_lag`.
    pub eddy_lag_work: f64,
    pub coil_damping_loss: f64,
    pub piston_damping_loss: f64,
    pub friction_loss: f64,
    /// Energy carried out by the jet (enthalpy flux B_af Q ln(1 + P/B_af)).
    pub jet_outflow: f64,
    /// Eq. 8's kinetic-energy flux int P Q dt (information; not in the balance).
    pub jet_kinetic_flux: f64,
    /// Changes of the stored energies between the start and the end of the run.
    pub delta_magnetic: f64,
    pub delta_semi_inductance: f64,
    pub delta_kinetic: f64,
    pub delta_spring: f64,
    pub delta_fluid: f64,
    /// Sum of stored-energy jumps at resets (pressure set to 0, tip velocity set to 0 or onto
    /// the slow manifold).
    pub reset_jumps: f64,
    /// Change of the tip's kinetic energy while it creeps (see above).
    pub creep_inertia: f64,
    /// input - losses - outflow - stored change + reset jumps: zero for an exact solution.
    pub residual: f64,
}

/// Stored energies at one state (J): magnetic, semi-inductance, kinetic, spring, fluid.
pub fn stored_energy(p: &JetParams, e: &JetTerms) -> [f64; 5] {
    let x = &e.x;
    let magnetic = 0.5 * p.coil_inductance_H * x.current_a * x.current_a;
    let (_, semi) = effects::semi_inductance_power_energy(p, x);
    let kinetic =
        0.5 * p.coil_mass_kg * x.coil_vel_m_s * x.coil_vel_m_s + 0.5 * p.piston_mass_kg * x.tip_vel_m_s * x.tip_vel_m_s;
    let spring = effects::tip_energy(p, e.compression);
    let u = e.pressure / p.bulk_modulus_Pa;
    let v_f = p.piston_area_m2 * (p.fluid_length_m - x.tip_pos_m);
    let fluid = p.bulk_modulus_Pa * v_f * ((1.0 + u) * u.ln_1p() - u);
    [magnetic, semi, kinetic, spring, fluid]
}

/// The powers at one state (W), in the order of [`EnergyBudget`]'s integrated fields.
fn powers(m: &JetInjector, e: &JetTerms) -> [f64; 10] {
    let p = m.params();
    let x = &e.x;
    let (semi_loss, _) = effects::semi_inductance_power_energy(p, x);
    let b = p.bulk_modulus_Pa;
    [
        e.volts * x.current_a,
        e.extra.coil_voltage_v * x.current_a
            + e.extra.coil_force_n * x.coil_vel_m_s
            + e.extra.piston_force_n * x.tip_vel_m_s,
        p.coil_resistance_ohm * x.current_a * x.current_a,
        semi_loss,
        (e.bl * x.current_a - e.motor_force) * x.coil_vel_m_s,
        p.coil_damping_N_s_m * x.coil_vel_m_s * x.coil_vel_m_s,
        p.piston_damping_N_s_m * x.tip_vel_m_s * x.tip_vel_m_s,
        m.friction_force(e) * x.tip_vel_m_s,
        b * e.flow * (e.pressure / b).ln_1p(),
        e.pressure * e.flow,
    ]
}

/// The observer that fills an [`EnergyBudget`].
#[derive(Clone, Debug)]
pub struct EnergyAudit {
    model: JetInjector,
    integrals: [f64; 10],
    start: Option<[f64; 5]>,
    end: [f64; 5],
    reset_jumps: f64,
    creeping: bool,
    creep_inertia: f64,
}

impl EnergyAudit {
    /// An audit of a run of `model` (a clone: its parameters, drive and friction law are used,
    /// and its creep mode at the start, followed through the run's creep events).
    pub fn new(model: &JetInjector) -> Self {
        EnergyAudit {
            model: model.clone(),
            integrals: [0.0; 10],
            start: None,
            end: [0.0; 5],
            reset_jumps: 0.0,
            creeping: model.is_creeping(),
            creep_inertia: 0.0,
        }
    }

    fn stored(&self, t: f64, y: &JetState) -> [f64; 5] {
        stored_energy(self.model.params(), &self.model.terms_at(t, y))
    }

    /// The budget so far.
    pub fn budget(&self) -> EnergyBudget {
        let s0 = self.start.unwrap_or(self.end);
        let d: Vec<f64> = (0..5).map(|i| self.end[i] - s0[i]).collect();
        let g = &self.integrals;
        let mut b = EnergyBudget {
            electrical_input: g[0],
            extra_input: g[1],
            resistive_loss: g[2],
            semi_inductance_loss: g[3],
            eddy_lag_work: g[4],
            coil_damping_loss: g[5],
            piston_damping_loss: g[6],
            friction_loss: g[7],
            jet_outflow: g[8],
            jet_kinetic_flux: g[9],
            delta_magnetic: d[0],
            delta_semi_inductance: d[1],
            delta_kinetic: d[2],
            delta_spring: d[3],
            delta_fluid: d[4],
            reset_jumps: self.reset_jumps,
            creep_inertia: self.creep_inertia,
            residual: 0.0,
        };
        b.residual = b.electrical_input + b.extra_input
            - (b.resistive_loss
                + b.semi_inductance_loss
                + b.eddy_lag_work
                + b.coil_damping_loss
                + b.piston_damping_loss)
            - (b.friction_loss + b.jet_outflow)
            - d.iter().sum::<f64>()
            + b.reset_jumps
            + b.creep_inertia;
        b
    }
}

impl Observer<{ super::state::JET_N }> for EnergyAudit {
    fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<{ super::state::JET_N }>) {
        if self.start.is_none() {
            self.start = Some(self.stored(t0, &dense(t0)));
        }
        // Each step sees one smooth piece of the drive (steps land on its breakpoints); take the
        // voltage of the piece that holds the step's midpoint.
        let piece = self.model.drive().piece_at(0.5 * (t0 + t1));
        // One state evaluation per node serves all ten powers.
        let mut acc = [0.0; 10];
        let h = t1 - t0;
        if h > 0.0 {
            for &(xn, w) in GL5.iter() {
                let t = t0 + xn * h;
                let e = self.model.terms(t, &dense(t), self.model.drive().voltage_on(piece, t));
                let pw = powers(&self.model, &e);
                for (a, p) in acc.iter_mut().zip(pw) {
                    *a += w * p;
                }
            }
        }
        for (g, a) in self.integrals.iter_mut().zip(acc) {
            *g += a * h;
        }
        self.end = self.stored(t1, &dense(t1));
        if self.creeping {
            // A step never spans a mode switch (steps end at events): m_p v v' integrated exactly.
            let (v0, v1) = (dense(t0)[TIP_VEL], dense(t1)[TIP_VEL]);
            self.creep_inertia += 0.5 * self.model.params().piston_mass_kg * (v1 * v1 - v0 * v0);
        }
    }

    fn event(&mut self, t: f64, label: &'static str, before: &JetState, after: &JetState) {
        if label == CREEP_ENTER {
            self.creeping = true;
        } else if label == CREEP_EXIT {
            self.creeping = false;
        }
        let b = self.stored(t, before);
        let a = self.stored(t, after);
        self.reset_jumps += a.iter().sum::<f64>() - b.iter().sum::<f64>();
        self.end = a;
    }
}

//! The one place where user-defined terms enter the gas injector's right-hand side
//! (docs/effects.md, "What a user-defined effect is"): an extra needle force, an extra coil
//! voltage and a flow-area factor. Absent terms are 0, 0 and 1.

use crate::hybrid::system::State;

/// What a user term may read besides (t, state): the inputs of the model at that instant.
/// All in the model's dimensionless units (force in k x_max, voltage in V, pressure in p_amb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GasInputs {
    /// The supply is on (inside the pulse).
    pub supply_on: bool,
    /// P = p / p_amb, the rail pressure now (sagging when `rail_pressure_drop` is on).
    pub pressure_ratio: f64,
    /// The electromagnetic force acting on the needle now (eq. 10's (g1 + g2 I)^2, with effects).
    pub em_force: f64,
}

/// User-defined slot terms, evaluated inside the integrator. The state is the model's
/// [X, X', I, integral of area factor dtheta, lagged force, p/p_set]; `t` is theta = omega_n t.
pub trait GasExtraTerms {
    /// Extra force on the needle (slot `needle_force`), in units of k x_max, added to eq. 10.
    fn needle_force(&self, _t: f64, _y: &State<6>, _inputs: &GasInputs) -> f64 {
        0.0
    }
    /// Extra coil voltage (slot `coil_voltage`) in units of V, added to eq. 13 while the supply is on.
    fn coil_voltage(&self, _t: f64, _y: &State<6>, _inputs: &GasInputs) -> f64 {
        0.0
    }
    /// Factor on the flow area (slot `flow_area_factor`), multiplying A_out of eq. 16 (clamped >= 0).
    fn flow_area_factor(&self, _t: f64, _y: &State<6>, _inputs: &GasInputs) -> f64 {
        1.0
    }
}

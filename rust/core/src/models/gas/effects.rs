//! Effects: physical mechanisms that paper 001's base model leaves out (docs/effects.md, gas table).
//!
//! Each effect is an optional term of [`super::model::GasInjector`], OFF at its null value (the base
//! model is every effect at null, bit for bit), and enters the equations smoothly enough that the
//! predictions are differentiable in its parameter at the null value (one-sided where the null
//! value is a bound), so that a score test can see it.
//!
//! | name | parameter [unit] | null | bounds | term (dimensionless form, theta = omega_n t) |
//! | --- | --- | --- | --- | --- |
//! | `lift_saturated_flow` | `lift_saturation` s [-] | 0 | [0, 0.9] | A_out = A_FO min(1, X/(1-s)) |
//! | `eddy_current_lag` | `tau_eddy_ms` [ms] | 0 | [0, 10] | tau dF/dt = F_static(I) - F (state y4) |
//! | `supply_droop` | `source_resistance_ohm` [ohm] | 0 | [0, 1000] | V_eff = V - R_s i |
//! | `current_decay` | `tau_off_ms` [ms] | 0 | [0, 10] | after the pulse tau_off di/dt = -i |
//! | `gap_dependent_force` | `gap_force_gain` g [-] | 0 | [0, 10] | F_em -> F_em (1 + g X) |
//! | `asymmetric_restitution` | `xi_seat_delta` d [-] | 0 | (-xi, 1 - xi) | xi_seat = xi + d, xi_stop = xi |
//! | `rail_pressure_drop` | `rail_compliance` kappa [bar/mg] | 0 | [0, 10] | dp/dt = -kappa m_dot + (p_set - p)/tau_reg (state y5 = p/p_set) |
//!
//! The rail regulator time constant is fixed at [`RAIL_REGULATOR_TAU_MS`] = 5 ms.

use crate::error::{check_range, SolveError};

/// Regulator time constant of `rail_pressure_drop` [ms] (fixed; docs/effects.md asks for a fixed,
/// documented value). 5 ms: a pneumatic pressure regulator recovers within a few engine cycles'
/// worth of injections, slower than one injection (1-6 ms) so that the sag within a pulse shows.
pub const RAIL_REGULATOR_TAU_MS: f64 = 5.0;

/// The effect parameters; `Default` is every effect off (the paper's base model).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct GasEffects {
    /// `lift_saturated_flow`: the flow area stops growing once the curtain area exceeds the
    /// seat/nozzle area (the paper assumes A_out = X A_FO up to full lift, eq. 16).
    /// A_out = A_FO min(1, X / (1 - s)); s in [0, 0.9], null 0; dimensionless.
    /// Differentiable at s = 0 from the right: d A_out / ds = A_FO X.
    /// Source: docs/effects.md; curtain area pi d x vs. seat area (standard poppet-valve flow).
    pub lift_saturation: f64,
    /// `eddy_current_lag`: eddy currents in the core delay the magnetic force behind the
    /// current (the paper's force is static, eq. 6). tau dF/dt = F_static(I) - F, F the force on
    /// the needle; one extra state (y4). tau in ms, [0, 10], null 0 (F = F_static).
    /// Source: docs/effects.md; first-order eddy-current models of solenoid actuators.
    pub tau_eddy_ms: f64,
    /// `supply_droop`: the driver has a source resistance, so the coil sees V - R_s i.
    /// In eq. 13: I' = (1 - (R_s/R) I - I - (l1 + l2 I) X') / Theta. ohm, [0, 1000], null 0.
    /// Source: docs/effects.md (the paper's Fig. 2 drives the coil from a supply through an IGBT).
    pub source_resistance_ohm: f64,
    /// `current_decay`: after the pulse the current decays through the flyback path instead of
    /// dropping to zero at once (paper section 1: "instantaneous drop"). tau_off di/dt = -i
    /// (back-EMF neglected in the flyback path); ms, [0, 10], null 0 (i = 0 at once).
    /// Source: docs/effects.md.
    pub tau_off_ms: f64,
    /// `gap_dependent_force`: the magnetic force grows as the air gap closes (the paper assumes
    /// dL/dx = dc1/dx = dc2/dx = 0, section 2.2). F_em -> F_em (1 + g X); [0, 10], null 0.
    /// Source: docs/effects.md; reluctance force ~ 1/gap^2 linearised about the seat.
    pub gap_force_gain: f64,
    /// `asymmetric_restitution`: the seat and the lift stop have different restitution (the
    /// paper uses one xi, eq. 12). xi_seat = xi + d, xi_stop = xi; d in (-xi, 1 - xi), null 0.
    /// Source: docs/effects.md.
    pub xi_seat_delta: f64,
    /// `rail_pressure_drop`: the upstream pressure sags while gas flows out of a finite rail
    /// volume and recovers through the regulator (paper: gas flow transients neglected).
    /// dp/dt = -kappa m_dot + (p_set - p) / tau_reg, tau_reg = [`RAIL_REGULATOR_TAU_MS`];
    /// kappa in bar per mg of injected gas, [0, 10], null 0. The sagging p drives the flow
    /// (eq. 15), the gas force (eq. 10) and the release law (eq. 17). One extra state (y5 = p/p_set).
    /// A rail of volume V_r holding an ideal gas gives kappa = R' T / V_r (air, 293 K, 20 cm^3:
    /// 0.042 bar/mg). Source: docs/effects.md.
    pub rail_compliance: f64,
}

/// Catalogue entry of one effect (for the CLI, JSON and Python).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffectInfo {
    pub name: &'static str,
    pub parameter: &'static str,
    pub unit: &'static str,
    pub null: f64,
    pub lower: f64,
    pub upper: f64,
    /// The bounds are open (the parameter may not reach them).
    pub open_bounds: bool,
    pub term: &'static str,
}

/// The seven effects of docs/effects.md. `asymmetric_restitution`'s bounds depend on xi: the
/// catalogue gives those of the paper's xi = 0.55; [`GasEffects::validate`] uses the actual xi.
pub const GAS_EFFECTS: [EffectInfo; 7] = [
    EffectInfo {
        name: "lift_saturated_flow",
        parameter: "lift_saturation",
        unit: "1",
        null: 0.0,
        lower: 0.0,
        upper: 0.9,
        open_bounds: false,
        term: "A_out = A_FO * min(1, X / (1 - s))",
    },
    EffectInfo {
        name: "eddy_current_lag",
        parameter: "tau_eddy_ms",
        unit: "ms",
        null: 0.0,
        lower: 0.0,
        upper: 10.0,
        open_bounds: false,
        term: "tau dF/dt = F_static(I) - F",
    },
    EffectInfo {
        name: "supply_droop",
        parameter: "source_resistance_ohm",
        unit: "ohm",
        null: 0.0,
        lower: 0.0,
        upper: 1000.0,
        open_bounds: false,
        term: "V_eff = V - R_s i",
    },
    EffectInfo {
        name: "current_decay",
        parameter: "tau_off_ms",
        unit: "ms",
        null: 0.0,
        lower: 0.0,
        upper: 10.0,
        open_bounds: false,
        term: "after the pulse: tau_off di/dt = -i",
    },
    EffectInfo {
        name: "gap_dependent_force",
        parameter: "gap_force_gain",
        unit: "1",
        null: 0.0,
        lower: 0.0,
        upper: 10.0,
        open_bounds: false,
        term: "F_em -> F_em * (1 + g X)",
    },
    EffectInfo {
        name: "asymmetric_restitution",
        parameter: "xi_seat_delta",
        unit: "1",
        null: 0.0,
        lower: -0.55,
        upper: 0.45,
        open_bounds: true,
        term: "xi_seat = xi + d, xi_stop = xi",
    },
    EffectInfo {
        name: "rail_pressure_drop",
        parameter: "rail_compliance",
        unit: "bar/mg",
        null: 0.0,
        lower: 0.0,
        upper: 10.0,
        open_bounds: false,
        term: "dp/dt = -kappa m_dot + (p_set - p) / tau_reg, tau_reg = 5 ms",
    },
];

impl GasEffects {
    /// Every effect off.
    pub fn none() -> Self {
        Self::default()
    }

    /// Check the bounds; `xi` is the restitution of the parameter set (for `xi_seat_delta`).
    pub fn validate(&self, xi: f64) -> Result<(), SolveError> {
        for (info, v) in GAS_EFFECTS.iter().zip(self.values()) {
            if info.parameter == "xi_seat_delta" {
                let (lo, hi) = (-xi, 1.0 - xi);
                // Open bounds (sqrt(xi_seat) is not differentiable at 0); the null is always allowed.
                let ok = v.is_finite() && (v == 0.0 || (v > lo && v < hi));
                if !ok {
                    return Err(SolveError::InvalidInput(format!(
                        "xi_seat_delta = {v} is outside the allowed range ({lo}, {hi}) (xi_seat = xi + d must stay in (0, 1) for xi = {xi})"
                    )));
                }
            } else {
                check_range(info.parameter, v, info.lower, info.upper)?;
            }
        }
        Ok(())
    }

    /// Values in catalogue order.
    pub fn values(&self) -> [f64; 7] {
        [
            self.lift_saturation,
            self.tau_eddy_ms,
            self.source_resistance_ohm,
            self.tau_off_ms,
            self.gap_force_gain,
            self.xi_seat_delta,
            self.rail_compliance,
        ]
    }

    /// (parameter name, value) pairs.
    pub fn to_pairs(&self) -> Vec<(&'static str, f64)> {
        GAS_EFFECTS.iter().map(|i| i.parameter).zip(self.values()).collect()
    }

    /// Overwrite the named parameters (parameter names, or effect names as aliases). Not validated
    /// here (the bound of `xi_seat_delta` needs xi): the model validates.
    pub fn with_pairs(&self, pairs: &[(String, f64)]) -> Result<Self, SolveError> {
        let mut o = *self;
        for (name, v) in pairs {
            let slot = GAS_EFFECTS.iter().position(|i| i.parameter == name || i.name == name);
            match slot {
                Some(0) => o.lift_saturation = *v,
                Some(1) => o.tau_eddy_ms = *v,
                Some(2) => o.source_resistance_ohm = *v,
                Some(3) => o.tau_off_ms = *v,
                Some(4) => o.gap_force_gain = *v,
                Some(5) => o.xi_seat_delta = *v,
                Some(6) => o.rail_compliance = *v,
                _ => {
                    let names: Vec<&str> = GAS_EFFECTS.iter().map(|i| i.parameter).collect();
                    return Err(SolveError::InvalidInput(format!(
                        "unknown effect parameter {name:?}; known: {}",
                        names.join(", ")
                    )));
                }
            }
        }
        Ok(o)
    }

    /// True when every effect is at its null value.
    pub fn is_null(&self) -> bool {
        self.values().iter().all(|v| *v == 0.0)
    }
}

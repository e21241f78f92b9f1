//! User-defined effects without recompiling (issue 6, part 2): expressions over a model's state,
//! inputs and the user's own parameters, attached to named slots, parsed once
//! ([`crate::expr::Expr`]) and evaluated inside the integrator through each model's user-term
//! hook ([`GasExtraTerms`], [`JetExtraTerms`]).
//!
//! Gas injector (paper 001's dimensionless units, docs/effects.md):
//! - slots `needle_force` (added to eq. 10, units of k x_max), `coil_voltage` (added to eq. 13,
//!   units of the supply voltage V), `flow_area_factor` (multiplies A_out, eq. 16);
//! - variables `t_ms`, `X` (lift / x_max), `dX` (X' = dX/dtheta), `I` (i / (V/R)), `i_A`,
//!   `P` (p / p_amb now), `F_em` (eq. 10's electromagnetic force now), `on` (1 in the pulse).
//!
//! Jet injector (SI, docs/models/jet.md):
//! - slots `piston_force` [N], `coil_force` [N], `coil_voltage` [V], `flow_area_factor`;
//! - variables `t_ms`, `i_A`, `y1_mm` (coil displacement), `v1` [m/s], `y2_mm` (tip advance),
//!   `v2` [m/s], `P_MPa`, `d_mm` (tip compression), `V` (drive voltage).
//!
//! Several terms on one slot add up (forces, voltages) or multiply (factors).

use crate::error::SolveError;
use crate::expr::Expr;
use crate::models::gas::extra::{GasExtraTerms, GasInputs};
use crate::models::jet::effects::{ExtraTerms, JetExtraTerms};
use crate::models::jet::state::JetVars;
use crate::hybrid::system::State;

pub const GAS_SLOTS: [&str; 3] = ["needle_force", "coil_voltage", "flow_area_factor"];
pub const GAS_VARIABLES: [&str; 8] = ["t_ms", "X", "dX", "I", "i_A", "P", "F_em", "on"];
pub const JET_SLOTS: [&str; 4] = ["piston_force", "coil_force", "coil_voltage", "flow_area_factor"];
pub const JET_VARIABLES: [&str; 9] = ["t_ms", "i_A", "y1_mm", "v1", "y2_mm", "v2", "P_MPa", "d_mm", "V"];

/// Compiled user terms: one expression per term, each on a slot, over the model's variables
/// followed by the user's parameters (whose values are fixed per instance).
#[derive(Clone, Debug)]
pub struct CustomTerms {
    /// (slot index, expression)
    terms: Vec<(usize, Expr)>,
    n_model_vars: usize,
    /// Parameter values, appended to the model variables at evaluation.
    params: Vec<f64>,
    /// Time scale: model time units per ms.
    time_per_ms: f64,
    /// Current scale V/R [A] (gas) to offer `i_A`.
    current_scale: f64,
}

const MAX_VARS: usize = 32;

impl CustomTerms {
    /// Compile `terms` (slot name, expression) for a model with `slots` and `variables`; the
    /// user's parameter names and values come last.
    pub fn compile(
        slots: &[&str],
        variables: &[&str],
        terms: &[(String, String)],
        param_names: &[String],
        param_values: &[f64],
    ) -> Result<Self, SolveError> {
        if param_names.len() != param_values.len() {
            return Err(SolveError::InvalidInput(format!(
                "{} parameter names but {} values",
                param_names.len(),
                param_values.len()
            )));
        }
        if variables.len() + param_names.len() > MAX_VARS {
            return Err(SolveError::InvalidInput(format!("at most {} user parameters", MAX_VARS - variables.len())));
        }
        for (n, v) in param_names.iter().zip(param_values) {
            if variables.contains(&n.as_str()) {
                return Err(SolveError::InvalidInput(format!("parameter name {n:?} shadows a model variable")));
            }
            if !v.is_finite() {
                return Err(SolveError::InvalidInput(format!("parameter {n} = {} is not a finite number", crate::error::short(*v))));
            }
        }
        let mut names: Vec<&str> = variables.to_vec();
        names.extend(param_names.iter().map(|s| s.as_str()));
        let mut compiled = Vec::with_capacity(terms.len());
        for (slot, src) in terms {
            let k = slots.iter().position(|s| s == slot).ok_or_else(|| {
                SolveError::InvalidInput(format!("unknown slot {slot:?}; allowed: {}", slots.join(", ")))
            })?;
            compiled.push((k, Expr::parse(src, &names)?));
        }
        Ok(CustomTerms { terms: compiled, n_model_vars: variables.len(), params: param_values.to_vec(), time_per_ms: 1.0, current_scale: 1.0 })
    }

    /// Set the model's time and current scales (gas: theta per ms, V/R).
    pub fn with_scales(mut self, time_per_ms: f64, current_scale: f64) -> Self {
        self.time_per_ms = time_per_ms;
        self.current_scale = current_scale;
        self
    }

    /// The variable vector: the model's variables, then the user's parameters.
    #[inline]
    fn vars(&self, model_vars: &[f64]) -> [f64; MAX_VARS] {
        let mut buf = [0.0f64; MAX_VARS];
        buf[..self.n_model_vars].copy_from_slice(&model_vars[..self.n_model_vars]);
        buf[self.n_model_vars..self.n_model_vars + self.params.len()].copy_from_slice(&self.params);
        buf
    }

    /// The value of one slot: its terms summed (forces, voltages) or multiplied (factors).
    #[inline]
    fn slot(&self, vars: &[f64; MAX_VARS], slot: usize, factor: bool) -> f64 {
        let vars = &vars[..self.n_model_vars + self.params.len()];
        let mut out = if factor { 1.0 } else { 0.0 };
        for (k, e) in &self.terms {
            if *k == slot {
                let v = e.eval(vars);
                if factor {
                    out *= v
                } else {
                    out += v
                }
            }
        }
        out
    }

    fn has(&self, slot: usize) -> bool {
        self.terms.iter().any(|(k, _)| *k == slot)
    }
}

// Each slot evaluates only its own terms: the model asks for every slot on every step.
impl GasExtraTerms for CustomTerms {
    fn needle_force(&self, t: f64, y: &State<6>, inputs: &GasInputs) -> f64 {
        if !self.has(0) {
            return 0.0;
        }
        self.slot(&self.vars(&self.gas_vars(t, y, inputs)), 0, false)
    }
    fn coil_voltage(&self, t: f64, y: &State<6>, inputs: &GasInputs) -> f64 {
        if !self.has(1) {
            return 0.0;
        }
        self.slot(&self.vars(&self.gas_vars(t, y, inputs)), 1, false)
    }
    fn flow_area_factor(&self, t: f64, y: &State<6>, inputs: &GasInputs) -> f64 {
        if !self.has(2) {
            return 1.0;
        }
        self.slot(&self.vars(&self.gas_vars(t, y, inputs)), 2, true)
    }
}

impl CustomTerms {
    #[inline]
    fn gas_vars(&self, t: f64, y: &State<6>, inputs: &GasInputs) -> [f64; 8] {
        [
            t / self.time_per_ms,
            y[0],
            y[1],
            y[2],
            y[2] * self.current_scale,
            inputs.pressure_ratio,
            inputs.em_force,
            if inputs.supply_on { 1.0 } else { 0.0 },
        ]
    }
}

impl JetExtraTerms for CustomTerms {
    fn terms(&self, t: f64, x: &JetVars, drive_voltage: f64) -> ExtraTerms {
        let vars = self.vars(&[
            t * 1e3,
            x.current_a,
            x.coil_pos_m * 1e3,
            x.coil_vel_m_s,
            x.tip_pos_m * 1e3,
            x.tip_vel_m_s,
            x.pressure_pa * 1e-6,
            (x.coil_pos_m - x.tip_pos_m) * 1e3,
            drive_voltage,
        ]);
        ExtraTerms {
            piston_force_n: self.slot(&vars, 0, false),
            coil_force_n: self.slot(&vars, 1, false),
            coil_voltage_v: self.slot(&vars, 2, false),
            flow_area_factor: self.slot(&vars, 3, true),
        }
    }

    fn acts_on_piston(&self) -> bool {
        self.terms.iter().any(|(slot, _)| *slot == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_add_or_multiply_and_parameters_come_last() {
        let terms = vec![
            ("piston_force".to_string(), "-k * v2".to_string()),
            ("piston_force".to_string(), "1".to_string()),
            ("flow_area_factor".to_string(), "1 - c".to_string()),
            ("flow_area_factor".to_string(), "0.5".to_string()),
        ];
        let ct = CustomTerms::compile(&JET_SLOTS, &JET_VARIABLES, &terms, &["k".into(), "c".into()], &[2.0, 0.2]).unwrap();
        let x = JetVars { tip_vel_m_s: 3.0, ..Default::default() };
        let t = ct.terms(0.0, &x, 0.0);
        assert_eq!(t.piston_force_n, -5.0);
        assert_eq!(t.coil_force_n, 0.0);
        assert!((t.flow_area_factor - 0.4).abs() < 1e-15);
        // A piston term turns the jet's creep reduction off; other slots do not.
        assert!(ct.acts_on_piston());
        let flow = vec![("flow_area_factor".to_string(), "0.5".to_string())];
        assert!(!CustomTerms::compile(&JET_SLOTS, &JET_VARIABLES, &flow, &[], &[]).unwrap().acts_on_piston());
    }

    #[test]
    fn bad_slots_names_and_parameters_are_errors() {
        let t = |s: &str, e: &str| vec![(s.to_string(), e.to_string())];
        assert!(CustomTerms::compile(&GAS_SLOTS, &GAS_VARIABLES, &t("piston_force", "1"), &[], &[]).is_err());
        assert!(CustomTerms::compile(&GAS_SLOTS, &GAS_VARIABLES, &t("needle_force", "q * X"), &[], &[]).is_err());
        assert!(CustomTerms::compile(&GAS_SLOTS, &GAS_VARIABLES, &t("needle_force", "X"), &["X".into()], &[1.0]).is_err());
        assert!(CustomTerms::compile(&GAS_SLOTS, &GAS_VARIABLES, &t("needle_force", "a"), &["a".into()], &[f64::NAN]).is_err());
    }
}

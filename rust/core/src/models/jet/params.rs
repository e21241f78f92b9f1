//! Parameters of the needle-free jet injector (paper 000) and their validation.
//!
//! The default set is docs/models/jet.md: the paper's values (Table I, section II) plus the
//! project's choices for the values lost with Table II (R, L, m_c, m_p, K_p, A_p, L_f, rho) and for
//! the garbled ones (C_BF = 1.1, v_e = 0.01 m/s). The effect parameters
//! (docs/effects.md, jet table) default to their null values, so the default model is the
//! paper's base model. Names carry their units (`_ohm`, `_N_s_m` = N s/m, `_kg_m3` = kg/m^3, ...).
//!
//! One table ([`PARAM_SPECS`]) holds every parameter's name, paper symbol, unit, default,
//! allowed range and source; validation, name lookup and the bindings all read it.
//!
//! Every allowed range is finite: wide enough for any injector of this kind (two to five orders
//! of magnitude around the default, far beyond the plausible ranges fits use), narrow enough that
//! a unit slip or a runaway value (C_BF = 1e300) is refused at once instead of running a shot
//! whose stiffness needs millions of steps.

use crate::error::{short, SolveError};

pub use crate::models::spec::ParamSpec;

macro_rules! jet_params {
    ($( $(#[$attr:meta])* $field:ident : $sym:literal, $unit:literal, $default:expr,
        $lo_br:tt $lo:expr, $hi:expr ; $effect:expr, $doc:literal ; )*) => {
        /// The jet injector's parameters (SI unless the name says otherwise).
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct JetParams {
            $( #[doc = $doc] $(#[$attr])* pub $field: f64, )*
        }

        impl Default for JetParams {
            /// The default set of docs/models/jet.md, every effect at its null value.
            fn default() -> Self {
                JetParams { $( $field: $default, )* }
            }
        }

        /// Every parameter, in declaration order.
        pub const PARAM_SPECS: &[ParamSpec] = &[
            $( ParamSpec {
                name: stringify!($field),
                symbol: $sym,
                unit: $unit,
                default: $default,
                lo: $lo,
                lo_open: jet_params!(@open $lo_br),
                hi: $hi,
                effect: $effect,
                doc: $doc,
            }, )*
        ];

        impl JetParams {
            /// The value of the parameter called `name`.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($field) => Some(self.$field), )*
                    _ => None,
                }
            }

            fn slot(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $( stringify!($field) => Some(&mut self.$field), )*
                    _ => None,
                }
            }
        }
    };
    (@open "(") => { true };
    (@open "[") => { false };
}

jet_params! {
    // --- coil circuit (paper section II; R and L lost with Table II, spec table) ---
    coil_resistance_ohm: "R", "ohm", 8.4, "(" 0.0, 1e3; None,
        "Coil resistance R. Chosen (docs/models/jet.md): set by the steady-state force balance at 180 m/s.";
    coil_inductance_H: "L", "H", 8.4e-3, "(" 0.0, 10.0; None,
        "Coil inductance L. Chosen (docs/models/jet.md): tau = L/R = 1 ms, the paper's measured time constant.";
    force_constant_N_A: "Bl", "N/A", 8.98, "(" 0.0, 1e3; None,
        "Force constant Bl0 (paper: 8.98 +- 1.51 N/A); constant unless bl_variation is on.";
    // --- mechanics, eqs. (1)-(2) ---
    coil_mass_kg: "m_c", "kg", 0.06, "(" 0.0, 10.0; None,
        "Moving coil mass m_c (chosen, docs/models/jet.md: coil with former; sets the overshoot with K_p).";
    piston_mass_kg: "m_p", "kg", 0.002, "(" 0.0, 10.0; None,
        "Piston mass m_p (chosen, docs/models/jet.md; results barely depend on it).";
    coil_damping_N_s_m: "D_C", "N s/m", 15.0, "[" 0.0, 1e5; None,
        "Coil damping D_C (paper Table I).";
    piston_damping_N_s_m: "D_P", "N s/m", 0.01, "[" 0.0, 1e5; None,
        "Piston damping D_P (paper Table I).";
    tip_stiffness_N_m: "K_p", "N/m", 1.0e5, "(" 0.0, 1e9; None,
        "Piston (rubber tip) stiffness K_p (chosen, docs/models/jet.md).";
    // --- friction, eqs. (3)-(5) ---
    preload_force_N: "F_P", "N", 4.0, "[" 0.0, 1e4; None,
        "Seal preload force F_P in F_C = F_P + C_CFF P (paper eq. 4, Table I).";
    coulomb_pressure_coeff_m2: "C_CFF", "m^2", 9.0e-6, "[" 0.0, 1e-3; None,
        "Coulomb forward friction coefficient C_CFF, pressure-dependent seal friction (eq. 4).";
    breakaway_ratio: "C_BF", "-", 1.1, "[" 1.0, 10.0; None,
        "Breakaway / Coulomb force ratio C_BF (eq. 3). Lost in the paper; default 1.1 chosen (docs/models/jet.md) \
         (above ~1.17 steady sliding turns into a stick-slip limit cycle).";
    stribeck_coeff_s_m: "C_TA", "s/m", 5.0, "[" 0.0, 1e4; None,
        "Stribeck transition coefficient C_TA (eq. 3, Table I).";
    viscous_friction_N_s_m: "C_VF", "N s/m", 9.36, "[" 0.0, 1e5; None,
        "Viscous friction coefficient C_VF (eq. 3, Table I).";
    regularization_speed_m_s: "v_e", "m/s", 0.01, "(" 0.0, 1.0; None,
        "Half-width v_e of eq. 5's straight line through zero (regularised friction only); \
         spec: 0.01 m/s makes eq. 5 continuous.";
    // --- fluid, eqs. (6)-(8) ---
    bulk_modulus_Pa: "B_af", "Pa", 6.4e8, "(" 0.0, 1e12; None,
        "Effective bulk modulus B_af of ampoule (9e8) in series with water (2.2e9), paper eq. 6.";
    orifice_radius_m: "r_o", "m", 96e-6, "(" 0.0, 0.1; None,
        "Orifice radius (paper: 96 um, A_o = pi r_o^2 = 2.895e-8 m^2); A_o must stay below A_p.";
    piston_area_m2: "A_p", "m^2", 9.62e-6, "(" 0.0, 1.0; None,
        "Piston area A_p (chosen, docs/models/jet.md: 3.5 mm bore).";
    fluid_length_m: "L_f", "m", 0.035, "(" 0.0, 10.0; None,
        "Fluid column length L_f at y2 = 0, eq. 7's denominator (chosen, docs/models/jet.md: ~0.34 mL).";
    density_kg_m3: "rho", "kg/m^3", 1000.0, "(" 0.0, 1e5; None,
        "Fluid density rho (water), eqs. 7-8.";
    laminar_jet_speed_m_s: "v_t", "m/s", 0.0625, "[" 0.0, 10.0; None,
        "Jet speed below which the orifice flow turns laminar (orifice.rs: eq. 8 regularised \
         below p_t = rho v_t^2 / 2). Default Re_cr nu / (2 r_o) with Re_cr = 12, nu = 1e-6 m^2/s; \
         0 = eq. 8 exactly.";
    // --- effects (docs/effects.md, jet table); null value = off ---
    semi_inductance_K: "K_s", "ohm s^0.5", 0.0, "[" 0.0, 1.0; Some("semi_inductance"),
        "Semi-inductance: extra coil impedance K (j omega)^0.5, realised as a fitted two-section \
         RL ladder (see effects.rs). Null 0.";
    tip_cubic_stiffness: "K_3", "N/m^3", 0.0, "[" 0.0, 1.0e12; Some("nonlinear_tip_stiffness"),
        "Nonlinear tip: F_tip = K_p d + K_3 d^3. Null 0.";
    bl_curvature: "b_2", "N/A/mm^2", 0.0, "[" -0.02, 0.02; Some("bl_variation"),
        "Bl(y1) = Bl0 + b_2 (d1 - 10 mm)^2, d1 = coil displacement in mm, held in [0, 20] mm. Null 0; bounds +-0.02 \
         give +-2 N/A at the stroke ends, the paper's measured +-1.51 N/A spread.";
    discharge_loss: "l", "-", 0.0, "[" 0.0, 0.5; Some("orifice_discharge"),
        "Vena contracta: Q = (1 - l) A_o sqrt(2 P / rho). Null 0.";
    orifice_compliance: "c_o", "1/MPa", 0.0, "[" 0.0, 0.1; Some("orifice_distension"),
        "Orifice widening under pressure: A_o(P) = A_o (1 + c_o P). Null 0.";
    tau_eddy_ms: "tau_e", "ms", 0.0, "[" 0.0, 10.0; Some("eddy_current_lag"),
        "Eddy-current lag of the motor force: tau_e dF/dt = Bl I - F. Null 0.";
}

impl JetParams {
    /// The names of all parameters, in declaration order.
    pub fn names() -> impl Iterator<Item = &'static str> {
        PARAM_SPECS.iter().map(|s| s.name)
    }

    /// The table row of parameter `name`.
    pub fn spec(name: &str) -> Option<&'static ParamSpec> {
        PARAM_SPECS.iter().find(|s| s.name == name)
    }

    /// Set parameter `name` after checking it against its own range (the cross-checks of
    /// [`validate`](Self::validate) run when a model is built).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), SolveError> {
        let spec = Self::spec(name).ok_or_else(|| {
            SolveError::InvalidInput(format!(
                "unknown jet-injector parameter {name:?}; known: {}",
                Self::names().collect::<Vec<_>>().join(", ")
            ))
        })?;
        spec.check(value)?;
        if let Some(slot) = self.slot(name) {
            *slot = value;
        }
        Ok(())
    }

    /// A copy with parameter `name` set.
    pub fn with(mut self, name: &str, value: f64) -> Result<Self, SolveError> {
        self.set(name, value)?;
        Ok(self)
    }

    /// Check every parameter against its range, and the relations between them.
    pub fn validate(&self) -> Result<(), SolveError> {
        for spec in PARAM_SPECS {
            // Every row names a field, so `get` finds it.
            let v = self.get(spec.name).unwrap_or(f64::NAN);
            spec.check(v)?;
        }
        let bl_min = self.force_constant_N_A + 100.0 * self.bl_curvature.min(0.0);
        if bl_min <= 0.0 {
            return Err(SolveError::InvalidInput(format!(
                "force_constant_N_A (Bl) = {} with bl_curvature (b_2) = {} N/A/mm^2 gives Bl = {} N/A at \
                 the ends of the stroke; allowed: force_constant_N_A + 100 mm^2 * min(bl_curvature, 0) > 0",
                short(self.force_constant_N_A),
                short(self.bl_curvature),
                short(bl_min)
            )));
        }
        let a_o = self.orifice_area_m2();
        if a_o >= self.piston_area_m2 {
            return Err(SolveError::InvalidInput(format!(
                "orifice_radius_m = {} gives an orifice area A_o = {a_o:e} m^2 that is not smaller than \
                 piston_area_m2 (A_p) = {:e} m^2; allowed: A_o < A_p",
                short(self.orifice_radius_m),
                self.piston_area_m2
            )));
        }
        Ok(())
    }

    /// Orifice area A_o = pi r_o^2 (m^2).
    #[inline]
    pub fn orifice_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.orifice_radius_m * self.orifice_radius_m
    }

    /// Electrical time constant L / R (s).
    pub fn coil_time_constant_s(&self) -> f64 {
        self.coil_inductance_H / self.coil_resistance_ohm
    }

    /// The effects that are on (parameter off its null value), by docs/effects.md name.
    pub fn active_effects(&self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = Vec::new();
        for spec in PARAM_SPECS {
            if let Some(effect) = spec.effect {
                if self.get(spec.name) != Some(spec.default) && !out.contains(&effect) {
                    out.push(effect);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_spec_set() {
        let p = JetParams::default();
        p.validate().unwrap();
        assert_eq!(p.breakaway_ratio, 1.1);
        assert_eq!(p.regularization_speed_m_s, 0.01);
        assert!((p.orifice_area_m2() - 2.895e-8).abs() < 0.001e-8);
        assert!((p.coil_time_constant_s() - 1e-3).abs() < 1e-15);
        assert!(p.active_effects().is_empty());
        assert_eq!(PARAM_SPECS.len(), 26);
        for s in PARAM_SPECS {
            assert!(s.allows(s.default), "{} default outside its range", s.name);
            assert!(s.hi.is_finite(), "{}: every allowed range is bounded", s.name);
        }
    }

    #[test]
    fn bad_values_name_parameter_value_and_range() {
        let cases = [
            ("coil_mass_kg", -0.06, "(0, 10]"),
            ("orifice_radius_m", -1e-6, "(0, 0.1]"),
            ("breakaway_ratio", 0.9, "[1, 10]"),
            ("breakaway_ratio", 1e300, "[1, 10]"),
            ("discharge_loss", 0.6, "[0, 0.5]"),
            ("coil_damping_N_s_m", f64::NAN, "[0, 100000]"),
            ("tip_stiffness_N_m", f64::INFINITY, "(0, 1e+9]"),
            ("bulk_modulus_Pa", 1e13, "(0, 1e+12]"),
        ];
        for (name, v, range) in cases {
            let mut p = JetParams::default();
            let err = p.set(name, v).unwrap_err();
            let SolveError::InvalidInput(msg) = err else { panic!("wrong error kind") };
            assert!(msg.contains(name) && msg.contains(range), "{msg}");
            assert!(msg.contains(&short(v)) && msg.len() < 120, "{msg}");
            // A value planted directly in the struct is caught by validate.
            if let Some(slot) = p.slot(name) {
                *slot = v;
            }
            assert!(matches!(p.validate(), Err(SolveError::InvalidInput(_))));
        }
        let mut p = JetParams::default();
        assert!(p.set("no_such_parameter", 1.0).is_err());
        let weak = JetParams { force_constant_N_A: 1.5, bl_curvature: -0.02, ..JetParams::default() };
        assert!(matches!(weak.validate(), Err(SolveError::InvalidInput(m)) if m.contains("bl_curvature")));
        p.orifice_radius_m = 2e-3; // area larger than the piston's
        let SolveError::InvalidInput(msg) = p.validate().unwrap_err() else { panic!() };
        assert!(msg.contains("A_o < A_p"), "{msg}");
    }

    #[test]
    fn effects_are_reported_by_name() {
        let p = JetParams::default().with("tau_eddy_ms", 0.2).unwrap().with("bl_curvature", -0.01).unwrap();
        assert_eq!(p.active_effects(), vec!["bl_variation", "eddy_current_lag"]);
    }
}

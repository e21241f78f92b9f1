//! Every parameter of the gas injector (paper 001) in both forms: public name, paper symbol,
//! unit, allowed range and meaning (docs/models/gas.md has the same table for readers).
//! Validation ([`super::params`]), the listings and the bindings read these tables; the defaults
//! are the paper set's ([`DimensionlessParams::paper`]).

use super::params::{DimensionlessParams, PhysicalParams};
use crate::error::SolveError;
use crate::models::spec::ParamSpec;

const INF: f64 = f64::INFINITY;

/// A parameter's description without its default (the default comes from the paper set).
struct Doc {
    name: &'static str,
    symbol: &'static str,
    unit: &'static str,
    lo: f64,
    lo_open: bool,
    hi: f64,
    doc: &'static str,
}

const fn d(name: &'static str, symbol: &'static str, unit: &'static str, lo: f64, hi: f64, doc: &'static str) -> Doc {
    Doc { name, symbol, unit, lo, lo_open: false, hi, doc }
}

const fn open(name: &'static str, symbol: &'static str, unit: &'static str, lo: f64, hi: f64, doc: &'static str) -> Doc {
    Doc { name, symbol, unit, lo, lo_open: true, hi, doc }
}

/// The operating conditions and the gas (both forms).
const CONDITIONS: [Doc; 5] = [
    d("supply_voltage_v", "V", "V", 1e-3, 1e4, "Supply voltage of the coil (paper: 13 V); sets the current scale V/R."),
    d("ambient_pressure_pa", "p_amb", "Pa", 1.0, 1e8, "Ambient (downstream) pressure, absolute (1.000 bar)."),
    d("temperature_k", "T", "K", 1.0, 5000.0, "Gas temperature upstream (293 K); enters the choked flow of eq. 15."),
    open("gas_nu", "nu", "1", 1.0, 3.0, "Isentropic exponent cp/cv of the gas (air: 1.4), eq. 15."),
    d("gas_r_j_per_kg_k", "R'", "J/(kg K)", 1.0, 1e5, "Specific gas constant (air: 287 J/(kg K)), eq. 15."),
];

/// The dimensionless groups of eqs. 9-14 (Tables 3, 4), the release law of eq. 17, the flow
/// area and the scales that make the groups physical again, in [`DimensionlessParams::to_pairs`]
/// order (conditions last).
const DIMENSIONLESS: [Doc; 24] = [
    d("g1_minus", "gamma1-", "1", 0.0, 1e3, "Force offset of the '-' magnetization branch (I < I_g), eq. 11; Table 3: 0."),
    d("g2_minus", "gamma2-", "1", 0.0, 1e3, "Force per current of the '-' branch, eq. 11; Table 4: 10.5 (fitted)."),
    d("l1_minus", "lambda1-", "1", -1e3, 1e3, "Back-EMF coefficient of the '-' branch, eq. 14; Table 3: 0."),
    d("l2_minus", "lambda2-", "1", -1e3, 1e3, "Back-EMF coefficient per current of the '-' branch, eq. 14; Table 4: 0.500 (fitted)."),
    d("theta_minus", "Theta-", "1", 1e-6, 1e6, "Electrical time constant L-/R of the '-' branch in units of 1/omega_n, eq. 14; Table 4: 1.40 (fitted)."),
    d("g1_plus", "gamma1+", "1", 0.0, 1e3, "Force offset of the '+' branch (I >= I_g); Table 3: 3.34 (eqs. 18-21 tie it to the '-' branch)."),
    d("g2_plus", "gamma2+", "1", 0.0, 1e3, "Force per current of the '+' branch; Table 3: 2.48."),
    d("l1_plus", "lambda1+", "1", -1e3, 1e3, "Back-EMF coefficient of the '+' branch; Table 3: 0.0490."),
    d("l2_plus", "lambda2+", "1", -1e3, 1e3, "Back-EMF coefficient per current of the '+' branch; Table 3: 0."),
    d("theta_plus", "Theta+", "1", 1e-6, 1e6, "Electrical time constant of the '+' branch; Table 3: 0.330."),
    d("zeta", "zeta", "1", 0.0, 100.0, "Damping ratio c omega_n / (2 k), eq. 10; Table 4: 0.0500 (fitted)."),
    d("g3", "gamma3", "1", 0.0, 1e4, "Gas force on the equivalent area S_eq per unit of p/p_amb, eq. 10; Table 4: 1.30 (fitted)."),
    d("g4", "gamma4", "1", 0.0, 1e4, "Coulomb friction F_fr / (k x_max), eq. 10; Table 4: 1.70 (fitted)."),
    d("g5", "gamma5", "1", -1e4, 1e4, "Ambient-pressure force on S minus the spring preload, over k x_max, eq. 10; Table 3: -0.375."),
    d("xi", "xi", "1", 0.0, 1.0, "Kinetic-energy ratio of an impact at either stop, eq. 12 (velocity ratio sqrt(xi)); Table 4: 0.550 (fitted)."),
    d("i_g", "I_g", "1", 1e-6, 1e6, "Current at the magnetization knee over V/R (Table 2: 1.00 A at 13 V / 5.40 ohm)."),
    d("release_i0sq_a2", "i0^2(p_amb)", "A^2", 0.0, 1e4, "Release law of eq. 17, Table 1: i0^2 at ambient pressure, (k delta + F_fr)/c2^2 = 0.114 A^2."),
    d("release_i0sq_per_bar_a2", "di0^2/dp", "A^2/bar", 0.0, 1e4, "Release law of eq. 17, Table 1: growth of i0^2 per bar above ambient, S*/c2^2 = 0.119 A^2/bar."),
    d("release_c1_over_c2_a", "c1/c2", "A", 0.0, 1e3, "Release law of eq. 17, Table 1: c1/c2 = 0 A."),
    d("a_fo_m2", "A_FO", "m^2", 0.0, 1e-2, "Effective flow area with the needle at its stop, eqs. 15-16; not in the paper, 2.0 mm^2 chosen (docs/models/gas.md)."),
    d("omega_n_rad_s", "omega_n", "rad/s", 1.0, 1e8, "Natural circular frequency sqrt(k/M) = 2 pi f_n, eq. 9; Table 5: f_n = 109 Hz (fitted)."),
    d("x_max_m", "x_max", "m", 1e-7, 1e-1, "Needle lift at the stop, eq. 9; Table 2: 0.300 mm."),
    d("stiffness_n_per_m", "k", "N/m", 1e-3, 1e9, "Spring constant, the force scale k x_max of eq. 10; Table 2: 1.60 N/mm."),
    d("resistance_ohm", "R", "ohm", 1e-4, 1e5, "Coil resistance, the current scale V/R of eq. 9; Table 2: 5.40 ohm."),
];

/// The physical (SI) form (Tables 2, 5), in [`PhysicalParams::to_pairs`] order (conditions last).
const PHYSICAL: [Doc; 25] = [
    d("mass_kg", "M", "kg", 1e-9, 1e3, "Moving mass of the needle (k / omega_n^2; Table 5's f_n = 109 Hz gives 3.41 g)."),
    d("stiffness_n_per_m", "k", "N/m", 1e-3, 1e9, "Spring constant; Table 2: 1.60 N/mm."),
    d("damping_n_s_per_m", "c", "N s/m", 0.0, 1e6, "Viscous damping; Table 5: 0.233 N s/m."),
    d("preload_m", "delta", "m", -1.0, 1.0, "Spring preload deformation; Table 2: 0.300 mm."),
    d("area_ambient_m2", "S", "m^2", 0.0, 1.0, "Needle area under the ambient pressure; Table 2: 3.00 mm^2."),
    d("area_equivalent_m2", "S_eq", "m^2", 0.0, 1.0, "Equivalent area under the gas pressure in flight; Table 5: 6.24 mm^2."),
    d("friction_n", "F_fr", "N", 0.0, 1e6, "Coulomb friction force; Table 5: 0.816 N."),
    d("x_max_m", "x_max", "m", 1e-7, 1e-1, "Needle lift at the stop; Table 2: 0.300 mm."),
    d("resistance_ohm", "R", "ohm", 1e-4, 1e5, "Coil resistance; Table 2: 5.40 ohm."),
    open("i_g_a", "i_g", "A", 0.0, INF, "Current at the magnetization knee; Table 2: 1.00 A."),
    d("inductance_minus_h", "L-", "H", 1e-9, 1e3, "Coil inductance below i_g (Table 2: 11.0 mH)."),
    d("c1_minus_sqrt_n", "c1-", "N^0.5", 0.0, 1e4, "Force law F = (c1 + c2 i)^2 below i_g, eq. 6: offset."),
    d("c2_minus_sqrt_n_per_a", "c2-", "N^0.5/A", 0.0, 1e4, "Force law below i_g, eq. 6: slope."),
    d("emf1_minus_v_s_per_m", "e1-", "V s/m", -1e6, 1e6, "Back-EMF e = (e1 + e2 i) dx/dt below i_g, eq. 13: offset."),
    d("emf2_minus_ohm_s_per_m", "e2-", "ohm s/m", -1e6, 1e6, "Back-EMF below i_g, eq. 13: slope."),
    d("inductance_plus_h", "L+", "H", 1e-9, 1e3, "Coil inductance above i_g (Table 2: 2.60 mH)."),
    d("c1_plus_sqrt_n", "c1+", "N^0.5", 0.0, 1e4, "Force law above i_g: offset."),
    d("c2_plus_sqrt_n_per_a", "c2+", "N^0.5/A", 0.0, 1e4, "Force law above i_g: slope."),
    d("emf1_plus_v_s_per_m", "e1+", "V s/m", -1e6, 1e6, "Back-EMF above i_g: offset."),
    d("emf2_plus_ohm_s_per_m", "e2+", "ohm s/m", -1e6, 1e6, "Back-EMF above i_g: slope."),
    d("xi", "xi", "1", 0.0, 1.0, "Kinetic-energy ratio of an impact, eq. 12; Table 4: 0.550."),
    d("release_i0sq_a2", "i0^2(p_amb)", "A^2", 0.0, 1e4, "Release law of eq. 17, Table 1: 0.114 A^2."),
    d("release_i0sq_per_bar_a2", "di0^2/dp", "A^2/bar", 0.0, 1e4, "Release law of eq. 17, Table 1: 0.119 A^2/bar."),
    d("release_c1_over_c2_a", "c1/c2", "A", 0.0, 1e3, "Release law of eq. 17, Table 1: 0 A."),
    d("a_fo_m2", "A_FO", "m^2", 0.0, 1e-2, "Effective flow area at full lift, eqs. 15-16 (2.0 mm^2 chosen)."),
];

impl Doc {
    fn spec(&self, default: f64) -> ParamSpec {
        ParamSpec {
            name: self.name,
            symbol: self.symbol,
            unit: self.unit,
            default,
            lo: self.lo,
            lo_open: self.lo_open,
            hi: self.hi,
            effect: None,
            doc: self.doc,
        }
    }
}

fn specs(docs: &[Doc], defaults: &[(&'static str, f64)]) -> Vec<ParamSpec> {
    docs.iter()
        .chain(CONDITIONS.iter())
        .map(|doc| doc.spec(defaults.iter().find(|(n, _)| *n == doc.name).map_or(f64::NAN, |(_, v)| *v)))
        .collect()
}

/// Every parameter of the dimensionless form, defaults from the paper set.
pub fn dimensionless_specs() -> Vec<ParamSpec> {
    specs(&DIMENSIONLESS, &DimensionlessParams::paper().to_pairs())
}

/// Every parameter of the physical form, defaults from the paper set.
pub fn physical_specs() -> Vec<ParamSpec> {
    specs(&PHYSICAL, &PhysicalParams::paper().to_pairs())
}

/// Check every (name, value) pair against its table entry (pairs without an entry are not
/// checked here).
fn check(docs: &[Doc], pairs: &[(&'static str, f64)]) -> Result<(), SolveError> {
    for (name, v) in pairs {
        if let Some(doc) = docs.iter().chain(CONDITIONS.iter()).find(|d| d.name == *name) {
            doc.spec(f64::NAN).check(*v)?;
        }
    }
    Ok(())
}

/// Validate a dimensionless set against [`dimensionless_specs`]' ranges.
pub fn check_dimensionless(p: &DimensionlessParams) -> Result<(), SolveError> {
    check(&DIMENSIONLESS, &p.to_pairs())
}

/// Validate a physical set against [`physical_specs`]' ranges.
pub fn check_physical(p: &PhysicalParams) -> Result<(), SolveError> {
    check(&PHYSICAL, &p.to_pairs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_of_both_forms_has_one_entry_and_its_default_is_allowed() {
        for (specs, pairs) in [
            (dimensionless_specs(), DimensionlessParams::paper().to_pairs()),
            (physical_specs(), PhysicalParams::paper().to_pairs()),
        ] {
            assert_eq!(specs.len(), pairs.len());
            for ((name, v), s) in pairs.iter().zip(&specs) {
                assert_eq!(*name, s.name);
                assert_eq!(v.to_bits(), s.default.to_bits(), "{name}");
                assert!(s.allows(*v), "{name} = {v} outside {}", s.range_text());
            }
        }
    }

    #[test]
    fn a_value_outside_its_range_names_the_parameter_and_the_range() {
        let mut p = DimensionlessParams::paper();
        p.xi = 1.5;
        let e = check_dimensionless(&p).unwrap_err().to_string();
        assert!(e.contains("xi") && e.contains("[0, 1]"), "{e}");
        let mut p = DimensionlessParams::paper();
        p.conditions.gas.nu = 1.0;
        let e = check_dimensionless(&p).unwrap_err().to_string();
        assert!(e.contains("gas_nu") && e.contains("(1, 3]"), "{e}");
    }
}

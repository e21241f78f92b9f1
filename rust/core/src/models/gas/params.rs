//! Parameters of the gas injector (paper 001) in both forms, with conversions both ways.
//!
//! - [`PhysicalParams`]: SI quantities of eq. 8, the R-L circuit of eq. 13 written in SI, the
//!   release law of eq. 17 / Table 1 and the flow area of eq. 16 (Tables 2 and 5).
//! - [`DimensionlessParams`]: the groups of eqs. 9-14 (Tables 3 and 4) plus the scales that make
//!   them physical again (omega_n, x_max, k, R) and the operating conditions they hold at.
//!
//! The groups depend on the operating conditions: V enters gamma2, lambda1 and I_g, p_amb enters
//! gamma3, gamma5 and P (docs/models/gas.md, "Scales"). The rail pressure is not part of either
//! set: it is an argument of every run (one chart = one pressure).
//!
//! Reading of the paper (docs/models/gas.md, "Reading the paper's formulas"):
//! - eq. 11 misprint: gamma1 = c1 / sqrt(k x_max), gamma2 = c2 (V/R) / sqrt(k x_max);
//! - eq. 13 in SI, with I = i R / V and theta = omega_n t:
//!   L di/dt = V - R i - (V l1 + R l2 i) / (x_max omega_n) * dx/dt, so the back-EMF is
//!   e = (emf1 + emf2 i) dx/dt with emf1 = V l1 / (x_max omega_n), emf2 = R l2 / (x_max omega_n);
//! - Theta = L omega_n / R (eq. 14).

use crate::error::{check_range, SolveError};
use std::f64::consts::PI;

/// One bar in Pa (Table 1 coefficients are per bar).
pub const BAR: f64 = 1.0e5;
/// The paper's measured inductance ratio L+/L- (Table 2: 2.60 mH / 11.0 mH), used by the
/// exactly continuous "+" set of eqs. 18-21.
pub const PAPER_INDUCTANCE_RATIO: f64 = 2.60 / 11.0;

/// The gas: isentropic exponent nu = cp/cv and specific gas constant R' (eq. 15).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gas {
    pub nu: f64,
    /// J/(kg K)
    pub r_specific: f64,
}

impl Gas {
    /// Air (docs/models/gas.md: nu = 1.4, R' = 287 J/(kg K)).
    pub const AIR: Gas = Gas { nu: 1.4, r_specific: 287.0 };

    /// f(nu) = sqrt(nu (2/(nu+1))^((nu+1)/(nu-1))) of eq. 15 (air: 0.68473).
    pub fn flow_function(&self) -> f64 {
        let nu = self.nu;
        (nu * (2.0 / (nu + 1.0)).powf((nu + 1.0) / (nu - 1.0))).sqrt()
    }

    /// The critical pressure ratio p/p_amb above which the flow is choked, ((nu+1)/2)^(nu/(nu-1))
    /// (air: 1.893). Eq. 15 assumes choked flow (paper: ratio >= 2).
    pub fn critical_pressure_ratio(&self) -> f64 {
        ((self.nu + 1.0) / 2.0).powf(self.nu / (self.nu - 1.0))
    }
}

/// Operating conditions that a parameter set holds at (everything but the rail pressure, which
/// is an argument of every run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditions {
    /// Supply voltage V [V] (paper: 13 V).
    pub supply_voltage: f64,
    /// Ambient (downstream) pressure p_amb [Pa, absolute] (spec: 1.000 bar).
    pub ambient_pressure: f64,
    /// Gas temperature T [K] (spec: 293 K).
    pub temperature: f64,
    pub gas: Gas,
}

impl Conditions {
    /// The paper's conditions: air at 293 K, 13 V, p_amb = 1.000 bar.
    pub const PAPER: Conditions =
        Conditions { supply_voltage: 13.0, ambient_pressure: 1.0e5, temperature: 293.0, gas: Gas::AIR };

    pub fn validate(&self) -> Result<(), SolveError> {
        check_range("supply_voltage_v", self.supply_voltage, 1e-3, 1e4)?;
        check_range("ambient_pressure_pa", self.ambient_pressure, 1.0, 1e8)?;
        check_range("temperature_k", self.temperature, 1.0, 5000.0)?;
        if !(self.gas.nu.is_finite() && self.gas.nu > 1.0 && self.gas.nu <= 3.0) {
            return Err(SolveError::InvalidInput(format!(
                "gas_nu = {} is outside the allowed range (1, 3] (isentropic exponent cp/cv)",
                self.gas.nu
            )));
        }
        check_range("gas_r_j_per_kg_k", self.gas.r_specific, 1.0, 1e5)?;
        Ok(())
    }
}

/// The empirical release law of eq. 17 with Table 1's coefficients:
/// i0 = sqrt(i0sq + i0sq_per_bar (p - p_amb)[bar]) - c1_over_c2, the largest current that keeps
/// the needle on the seat (spec: used for every pressure, also above 8 bar).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReleaseLaw {
    /// (k delta + F_fr) / (c2-)^2 [A^2] (Table 1: 0.114)
    pub i0sq: f64,
    /// S* / (c2-)^2 [A^2/bar] (Table 1: 0.119)
    pub i0sq_per_bar: f64,
    /// c1- / c2- [A] (Table 1: 0.00)
    pub c1_over_c2: f64,
}

impl ReleaseLaw {
    pub const PAPER: ReleaseLaw = ReleaseLaw { i0sq: 0.114, i0sq_per_bar: 0.119, c1_over_c2: 0.0 };

    /// The release current i0 [A] at rail pressure `p` and ambient `p_amb` [Pa] (eq. 17).
    /// Clamped at 0 where the law would give no real current (far below ambient).
    #[inline]
    pub fn i0(&self, p: f64, p_amb: f64) -> f64 {
        let sq = self.i0sq + self.i0sq_per_bar * (p - p_amb) / BAR;
        (sq.max(0.0).sqrt() - self.c1_over_c2).max(0.0)
    }

    pub fn validate(&self) -> Result<(), SolveError> {
        check_range("release_i0sq_a2", self.i0sq, 0.0, 1e4)?;
        check_range("release_i0sq_per_bar_a2", self.i0sq_per_bar, 0.0, 1e4)?;
        check_range("release_c1_over_c2_a", self.c1_over_c2, 0.0, 1e3)?;
        Ok(())
    }
}

/// One magnetization branch of the coil in SI (Fig. 7; eqs. 6, 13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoilBranch {
    /// L [H]
    pub inductance: f64,
    /// c1 of F_em = (c1 + c2 i)^2 [sqrt(N)]
    pub c1: f64,
    /// c2 [sqrt(N)/A]
    pub c2: f64,
    /// back-EMF coefficient at zero current, e = (emf1 + emf2 i) dx/dt [V s/m]
    pub emf1: f64,
    /// back-EMF coefficient per ampere [V s/(m A)] = [ohm s/m]
    pub emf2: f64,
}

/// One magnetization branch in the paper's dimensionless groups (Tables 3, 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BranchGroups {
    pub g1: f64,
    pub g2: f64,
    pub l1: f64,
    pub l2: f64,
    pub theta: f64,
}

/// The physical (SI) parameter set: eq. 8, the circuit of eq. 13 in SI, eq. 17, eq. 16.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalParams {
    /// needle mass M [kg] (= k / (2 pi f_n)^2; Table 5: f_n = 109 Hz -> 3.41 g)
    pub mass: f64,
    /// spring constant k [N/m] (Table 2: 1.60 N/mm)
    pub stiffness: f64,
    /// viscous damping c [N s/m] (Table 5: 0.233)
    pub damping: f64,
    /// spring preload deformation delta [m] (Table 2: 0.300 mm)
    pub preload: f64,
    /// needle area under ambient pressure S [m^2] (Table 2: 3.00 mm^2)
    pub area_ambient: f64,
    /// equivalent area under the gas pressure in flight S_eq [m^2] (Table 5: 6.24 mm^2)
    pub area_equivalent: f64,
    /// Coulomb friction F_fr [N] (Table 5: 0.816)
    pub friction: f64,
    /// needle lift x_max [m] (Table 2: 0.300 mm)
    pub x_max: f64,
    /// coil resistance R [ohm] (Table 2: 5.40)
    pub resistance: f64,
    /// current at the magnetization knee i_g [A] (Table 2: 1.00)
    pub i_g: f64,
    /// branch below i_g ("-")
    pub minus: CoilBranch,
    /// branch above i_g ("+")
    pub plus: CoilBranch,
    /// kinetic-energy restitution ratio xi in [0, 1] (eq. 12; Table 4: 0.550)
    pub xi: f64,
    pub release: ReleaseLaw,
    /// fully open effective flow area A_FO [m^2] (not in the paper; spec: 2.0 mm^2)
    pub a_fo: f64,
    pub conditions: Conditions,
}

/// The scales that turn the groups back into SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// omega_n = sqrt(k/M) [rad/s] (Table 5: 2 pi 109 Hz)
    pub omega_n: f64,
    /// x_max [m]
    pub x_max: f64,
    /// k [N/m] (force scale k x_max)
    pub stiffness: f64,
    /// R [ohm] (current scale V/R)
    pub resistance: f64,
}

/// The dimensionless parameter set (eqs. 9-14, Tables 3 and 4) with its scales.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DimensionlessParams {
    /// "-" branch (I < I_g)
    pub minus: BranchGroups,
    /// "+" branch (I >= I_g)
    pub plus: BranchGroups,
    /// zeta = c omega_n / (2k)
    pub zeta: f64,
    /// gamma3 = p_amb S_eq / (k x_max)
    pub g3: f64,
    /// gamma4 = F_fr / (k x_max)
    pub g4: f64,
    /// gamma5 = (p_amb S - k delta) / (k x_max)
    pub g5: f64,
    /// xi (eq. 12)
    pub xi: f64,
    /// I_g = i_g R / V
    pub i_g: f64,
    pub release: ReleaseLaw,
    /// A_FO [m^2]
    pub a_fo: f64,
    pub scales: Scales,
    pub conditions: Conditions,
}

impl DimensionlessParams {
    /// The paper set: Tables 3 and 4 exactly as printed, 13 V, air, A_FO = 2.0 mm^2,
    /// scales from Tables 2 and 5 (omega_n = 2 pi 109 Hz, x_max = 0.300 mm, k = 1.60 N/mm,
    /// R = 5.40 ohm), I_g = 1.00 A / (13 V / 5.40 ohm) = 0.41538.
    pub fn paper() -> Self {
        let conditions = Conditions::PAPER;
        let resistance = 5.40;
        DimensionlessParams {
            minus: BranchGroups { g1: 0.0, g2: 10.5, l1: 0.0, l2: 0.500, theta: 1.40 },
            plus: BranchGroups { g1: 3.34, g2: 2.48, l1: 0.0490, l2: 0.0, theta: 0.330 },
            zeta: 0.0500,
            g3: 1.30,
            g4: 1.70,
            g5: -0.375,
            xi: 0.550,
            i_g: 1.00 * resistance / conditions.supply_voltage,
            release: ReleaseLaw::PAPER,
            a_fo: 2.0e-6,
            scales: Scales { omega_n: 2.0 * PI * 109.0, x_max: 0.300e-3, stiffness: 1.60e3, resistance },
            conditions,
        }
    }

    /// The paper set with the "+" branch derived exactly from the "-" branch by eqs. 18-21
    /// (continuous force at I_g; g1+ = 3.3306 instead of Table 3's 3.34).
    pub fn paper_derived_plus() -> Self {
        Self::paper().with_derived_plus(PAPER_INDUCTANCE_RATIO)
    }

    /// The "+" branch from the "-" branch through eqs. 18-21 with L+/L- = `inductance_ratio`:
    /// g1+ = g2- (1 - L+/L-) I_g (eq. 18, with g1- = l1- = 0 and l2+ = 0), l1+ = l2- I_g L+/L-
    /// (eq. 19), Theta+ = Theta- L+/L- (eq. 20), g2+ = g2- L+/L- (eq. 21).
    pub fn with_derived_plus(&self, inductance_ratio: f64) -> Self {
        let r = inductance_ratio;
        let m = self.minus;
        let mut out = *self;
        out.plus = BranchGroups {
            g1: m.g2 * (1.0 - r) * self.i_g,
            g2: m.g2 * r,
            l1: m.l2 * self.i_g * r,
            l2: 0.0,
            theta: m.theta * r,
        };
        out
    }

    /// Set the fitted "-" groups (gamma2-, Theta-, lambda2-: the paper's calibration freed these)
    /// and let the "+" set follow through eqs. 18-21 with L+/L- and I_g fixed. Eqs. 18-21 make
    /// g1+, g2+ proportional to g2-, Theta+ to Theta-, lambda1+ to lambda2-, so the "+" groups are
    /// scaled by the same factors: exact for a derived set, and it keeps Table 3's rounding for the
    /// paper set (continuous in the fitted parameters). A "-" value of 0 sets the "+" ones to the
    /// eqs. 18-21 value 0 as well.
    pub fn with_fitted_minus(&self, g2_minus: f64, theta_minus: f64, l2_minus: f64) -> Self {
        fn follow(plus: f64, old: f64, new: f64) -> f64 {
            if old != 0.0 {
                plus * (new / old)
            } else {
                plus
            }
        }
        let mut out = *self;
        out.plus.g1 = follow(self.plus.g1, self.minus.g2, g2_minus);
        out.plus.g2 = follow(self.plus.g2, self.minus.g2, g2_minus);
        out.plus.theta = follow(self.plus.theta, self.minus.theta, theta_minus);
        out.plus.l1 = follow(self.plus.l1, self.minus.l2, l2_minus);
        out.minus.g2 = g2_minus;
        out.minus.theta = theta_minus;
        out.minus.l2 = l2_minus;
        out
    }

    /// Current scale V/R [A].
    #[inline]
    pub fn current_scale(&self) -> f64 {
        self.conditions.supply_voltage / self.scales.resistance
    }

    /// The release current in model units, I0 = i0(p) / (V/R) (eq. 17; 9 bar: 0.4289).
    pub fn release_current(&self, pressure: f64) -> f64 {
        self.release.i0(pressure, self.conditions.ambient_pressure) / self.current_scale()
    }

    /// The full-open mass flow at rail pressure `p` [kg/s]: A_FO p f(nu) / sqrt(R' T) (eq. 15).
    /// 9 bar air, 293 K, 2.0 mm^2: 4.2503e-3 kg/s = 4.2503 mg/ms.
    pub fn full_open_mass_flow(&self, pressure: f64) -> f64 {
        let c = &self.conditions;
        self.a_fo * pressure * c.gas.flow_function() / (c.gas.r_specific * c.temperature).sqrt()
    }

    /// The mass scale of eq. 16 [kg per theta-unit of integral X dtheta]:
    /// A_FO p f(nu) / (sqrt(R' T) omega_n).
    pub fn mass_scale(&self, pressure: f64) -> f64 {
        self.full_open_mass_flow(pressure) / self.scales.omega_n
    }

    /// The physical form (inverse of [`PhysicalParams::to_dimensionless`]).
    pub fn to_physical(&self) -> PhysicalParams {
        let s = &self.scales;
        let c = &self.conditions;
        let kx = s.stiffness * s.x_max;
        let sq = kx.sqrt();
        let v = c.supply_voltage;
        let r = s.resistance;
        let branch = |b: &BranchGroups| CoilBranch {
            inductance: b.theta * r / s.omega_n,
            c1: b.g1 * sq,
            c2: b.g2 * sq * r / v,
            emf1: b.l1 * v / (s.x_max * s.omega_n),
            emf2: b.l2 * r / (s.x_max * s.omega_n),
        };
        PhysicalParams {
            mass: s.stiffness / (s.omega_n * s.omega_n),
            stiffness: s.stiffness,
            damping: 2.0 * self.zeta * s.stiffness / s.omega_n,
            preload: (AMBIENT_AREA_GROUP - self.g5) * kx / s.stiffness,
            area_ambient: self.area_ambient_from(kx),
            area_equivalent: self.g3 * kx / c.ambient_pressure,
            friction: self.g4 * kx,
            x_max: s.x_max,
            resistance: r,
            i_g: self.i_g * v / r,
            minus: branch(&self.minus),
            plus: branch(&self.plus),
            xi: self.xi,
            release: self.release,
            a_fo: self.a_fo,
            conditions: *c,
        }
    }

    /// S from the paper's ambient-area group (see [`AMBIENT_AREA_GROUP`]).
    fn area_ambient_from(&self, kx: f64) -> f64 {
        AMBIENT_AREA_GROUP * kx / self.conditions.ambient_pressure
    }

    /// The same physics at another supply voltage: go to the physical form, change V, and
    /// recompute the groups (gamma2, lambda1, I_g change; the rest stays).
    pub fn at_supply_voltage(&self, supply_voltage: f64) -> Result<Self, SolveError> {
        check_range("supply_voltage_v", supply_voltage, 1e-3, 1e4)?;
        let mut p = self.to_physical();
        p.conditions.supply_voltage = supply_voltage;
        Ok(p.to_dimensionless())
    }

    /// Every parameter finite and in its allowed range ([`super::specs`]); the message names the
    /// parameter, its value and the allowed range.
    pub fn validate(&self) -> Result<(), SolveError> {
        super::specs::check_dimensionless(self)
    }

    /// (name, value) pairs of every parameter, the names used by JSON, Python and the CLI.
    pub fn to_pairs(&self) -> Vec<(&'static str, f64)> {
        let (m, p, s, c, r) = (&self.minus, &self.plus, &self.scales, &self.conditions, &self.release);
        vec![
            ("g1_minus", m.g1),
            ("g2_minus", m.g2),
            ("l1_minus", m.l1),
            ("l2_minus", m.l2),
            ("theta_minus", m.theta),
            ("g1_plus", p.g1),
            ("g2_plus", p.g2),
            ("l1_plus", p.l1),
            ("l2_plus", p.l2),
            ("theta_plus", p.theta),
            ("zeta", self.zeta),
            ("g3", self.g3),
            ("g4", self.g4),
            ("g5", self.g5),
            ("xi", self.xi),
            ("i_g", self.i_g),
            ("release_i0sq_a2", r.i0sq),
            ("release_i0sq_per_bar_a2", r.i0sq_per_bar),
            ("release_c1_over_c2_a", r.c1_over_c2),
            ("a_fo_m2", self.a_fo),
            ("omega_n_rad_s", s.omega_n),
            ("x_max_m", s.x_max),
            ("stiffness_n_per_m", s.stiffness),
            ("resistance_ohm", s.resistance),
            ("supply_voltage_v", c.supply_voltage),
            ("ambient_pressure_pa", c.ambient_pressure),
            ("temperature_k", c.temperature),
            ("gas_nu", c.gas.nu),
            ("gas_r_j_per_kg_k", c.gas.r_specific),
        ]
    }

    /// Start from `self` and overwrite the named values (unknown names are an error that lists the
    /// known ones). The result is validated.
    pub fn with_pairs(&self, pairs: &[(String, f64)]) -> Result<Self, SolveError> {
        let mut o = *self;
        for (name, v) in pairs {
            let v = *v;
            match name.as_str() {
                "g1_minus" => o.minus.g1 = v,
                "g2_minus" => o.minus.g2 = v,
                "l1_minus" => o.minus.l1 = v,
                "l2_minus" => o.minus.l2 = v,
                "theta_minus" => o.minus.theta = v,
                "g1_plus" => o.plus.g1 = v,
                "g2_plus" => o.plus.g2 = v,
                "l1_plus" => o.plus.l1 = v,
                "l2_plus" => o.plus.l2 = v,
                "theta_plus" => o.plus.theta = v,
                "zeta" => o.zeta = v,
                "g3" => o.g3 = v,
                "g4" => o.g4 = v,
                "g5" => o.g5 = v,
                "xi" => o.xi = v,
                "i_g" => o.i_g = v,
                "release_i0sq_a2" => o.release.i0sq = v,
                "release_i0sq_per_bar_a2" => o.release.i0sq_per_bar = v,
                "release_c1_over_c2_a" => o.release.c1_over_c2 = v,
                "a_fo_m2" => o.a_fo = v,
                "omega_n_rad_s" => o.scales.omega_n = v,
                "x_max_m" => o.scales.x_max = v,
                "stiffness_n_per_m" => o.scales.stiffness = v,
                "resistance_ohm" => o.scales.resistance = v,
                "supply_voltage_v" => o.conditions.supply_voltage = v,
                "ambient_pressure_pa" => o.conditions.ambient_pressure = v,
                "temperature_k" => o.conditions.temperature = v,
                "gas_nu" => o.conditions.gas.nu = v,
                "gas_r_j_per_kg_k" => o.conditions.gas.r_specific = v,
                other => return Err(unknown_name(other, &self.to_pairs())),
            }
        }
        o.validate()?;
        Ok(o)
    }
}

/// p_amb S / (k x_max) of the paper (Table 2: 1e5 Pa * 3.00 mm^2 / (1.60 N/mm * 0.300 mm) = 0.625).
/// gamma5 lumps the ambient-area force and the spring preload; the dimensionless set alone cannot
/// split them, so the physical form of a dimensionless set keeps this group of the paper and puts
/// the rest of gamma5 into the preload. Only gamma5 enters the model, so the split has no effect
/// on any prediction.
pub const AMBIENT_AREA_GROUP: f64 = 1.0e5 * 3.00e-6 / (1.60e3 * 0.300e-3);

fn unknown_name(name: &str, known: &[(&'static str, f64)]) -> SolveError {
    let names: Vec<&str> = known.iter().map(|(n, _)| *n).collect();
    SolveError::InvalidInput(format!("unknown parameter {name:?}; known: {}", names.join(", ")))
}

impl PhysicalParams {
    /// The paper set in physical form (the exact image of [`DimensionlessParams::paper`]).
    pub fn paper() -> Self {
        DimensionlessParams::paper().to_physical()
    }

    /// omega_n = sqrt(k / M) [rad/s].
    pub fn omega_n(&self) -> f64 {
        (self.stiffness / self.mass).sqrt()
    }

    /// The groups of eqs. 10-14 (eq. 11 read as gamma = c / sqrt(k x_max)).
    pub fn to_dimensionless(&self) -> DimensionlessParams {
        let w = self.omega_n();
        let c = &self.conditions;
        let kx = self.stiffness * self.x_max;
        let sq = kx.sqrt();
        let v = c.supply_voltage;
        let r = self.resistance;
        let branch = |b: &CoilBranch| BranchGroups {
            g1: b.c1 / sq,
            g2: b.c2 * (v / r) / sq,
            l1: b.emf1 * self.x_max * w / v,
            l2: b.emf2 * self.x_max * w / r,
            theta: b.inductance * w / r,
        };
        DimensionlessParams {
            minus: branch(&self.minus),
            plus: branch(&self.plus),
            zeta: self.damping * w / (2.0 * self.stiffness),
            g3: c.ambient_pressure * self.area_equivalent / kx,
            g4: self.friction / kx,
            g5: (c.ambient_pressure * self.area_ambient - self.stiffness * self.preload) / kx,
            xi: self.xi,
            i_g: self.i_g * r / v,
            release: self.release,
            a_fo: self.a_fo,
            scales: Scales { omega_n: w, x_max: self.x_max, stiffness: self.stiffness, resistance: r },
            conditions: *c,
        }
    }

    /// Every parameter finite and in its allowed range ([`super::specs`]), and the groups it
    /// makes in theirs (e.g. omega_n from k and M).
    pub fn validate(&self) -> Result<(), SolveError> {
        super::specs::check_physical(self)?;
        self.to_dimensionless().validate()
    }

    /// (name, value) pairs of every parameter (SI; the unit is in the name).
    pub fn to_pairs(&self) -> Vec<(&'static str, f64)> {
        let (m, p, c, r) = (&self.minus, &self.plus, &self.conditions, &self.release);
        vec![
            ("mass_kg", self.mass),
            ("stiffness_n_per_m", self.stiffness),
            ("damping_n_s_per_m", self.damping),
            ("preload_m", self.preload),
            ("area_ambient_m2", self.area_ambient),
            ("area_equivalent_m2", self.area_equivalent),
            ("friction_n", self.friction),
            ("x_max_m", self.x_max),
            ("resistance_ohm", self.resistance),
            ("i_g_a", self.i_g),
            ("inductance_minus_h", m.inductance),
            ("c1_minus_sqrt_n", m.c1),
            ("c2_minus_sqrt_n_per_a", m.c2),
            ("emf1_minus_v_s_per_m", m.emf1),
            ("emf2_minus_ohm_s_per_m", m.emf2),
            ("inductance_plus_h", p.inductance),
            ("c1_plus_sqrt_n", p.c1),
            ("c2_plus_sqrt_n_per_a", p.c2),
            ("emf1_plus_v_s_per_m", p.emf1),
            ("emf2_plus_ohm_s_per_m", p.emf2),
            ("xi", self.xi),
            ("release_i0sq_a2", r.i0sq),
            ("release_i0sq_per_bar_a2", r.i0sq_per_bar),
            ("release_c1_over_c2_a", r.c1_over_c2),
            ("a_fo_m2", self.a_fo),
            ("supply_voltage_v", c.supply_voltage),
            ("ambient_pressure_pa", c.ambient_pressure),
            ("temperature_k", c.temperature),
            ("gas_nu", c.gas.nu),
            ("gas_r_j_per_kg_k", c.gas.r_specific),
        ]
    }

    /// Start from `self` and overwrite the named values; validated.
    pub fn with_pairs(&self, pairs: &[(String, f64)]) -> Result<Self, SolveError> {
        let mut o = *self;
        for (name, v) in pairs {
            let v = *v;
            match name.as_str() {
                "mass_kg" => o.mass = v,
                "stiffness_n_per_m" => o.stiffness = v,
                "damping_n_s_per_m" => o.damping = v,
                "preload_m" => o.preload = v,
                "area_ambient_m2" => o.area_ambient = v,
                "area_equivalent_m2" => o.area_equivalent = v,
                "friction_n" => o.friction = v,
                "x_max_m" => o.x_max = v,
                "resistance_ohm" => o.resistance = v,
                "i_g_a" => o.i_g = v,
                "inductance_minus_h" => o.minus.inductance = v,
                "c1_minus_sqrt_n" => o.minus.c1 = v,
                "c2_minus_sqrt_n_per_a" => o.minus.c2 = v,
                "emf1_minus_v_s_per_m" => o.minus.emf1 = v,
                "emf2_minus_ohm_s_per_m" => o.minus.emf2 = v,
                "inductance_plus_h" => o.plus.inductance = v,
                "c1_plus_sqrt_n" => o.plus.c1 = v,
                "c2_plus_sqrt_n_per_a" => o.plus.c2 = v,
                "emf1_plus_v_s_per_m" => o.plus.emf1 = v,
                "emf2_plus_ohm_s_per_m" => o.plus.emf2 = v,
                "xi" => o.xi = v,
                "release_i0sq_a2" => o.release.i0sq = v,
                "release_i0sq_per_bar_a2" => o.release.i0sq_per_bar = v,
                "release_c1_over_c2_a" => o.release.c1_over_c2 = v,
                "a_fo_m2" => o.a_fo = v,
                "supply_voltage_v" => o.conditions.supply_voltage = v,
                "ambient_pressure_pa" => o.conditions.ambient_pressure = v,
                "temperature_k" => o.conditions.temperature = v,
                "gas_nu" => o.conditions.gas.nu = v,
                "gas_r_j_per_kg_k" => o.conditions.gas.r_specific = v,
                other => return Err(unknown_name(other, &self.to_pairs())),
            }
        }
        o.validate()?;
        Ok(o)
    }
}

/// Check a rail pressure [Pa, absolute]: finite, at most 1000 bar, and above the ambient
/// pressure (eq. 15 is an outflow through the nozzle; at or below p_amb nothing flows out, and the
/// closing force of eq. 10 may no longer beat friction, so the needle would never close).
pub fn check_pressure(pressure: f64, ambient_pressure: f64) -> Result<f64, SolveError> {
    if !(pressure.is_finite() && pressure > 0.0 && pressure <= 1e8) {
        return Err(SolveError::InvalidInput(format!(
            "pressure = {pressure} Pa is outside the allowed range (0, 1e8] Pa (absolute rail pressure)"
        )));
    }
    if pressure <= ambient_pressure {
        return Err(SolveError::InvalidInput(format!(
            "pressure = {} bar is not above the ambient pressure {} bar: no gas flows out (the mass model, \
             paper 001 eq. 15, needs an absolute rail pressure above p_amb; it is exact, choked, from 1.89 p_amb for air)",
            pressure / 1e5,
            ambient_pressure / 1e5
        )));
    }
    Ok(pressure)
}

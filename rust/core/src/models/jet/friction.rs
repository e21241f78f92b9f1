//! Piston friction, paper 000 eqs. (3)-(5) (Armstrong-Helouvry / Canudas de Wit), in the two
//! forms the model offers.
//!
//! ```text
//! F_fr = F_C (1 + (C_BF - 1) exp(-C_TA |v|)) sign(v) + C_VF v        (eq. 3)
//! F_C  = F_P + C_CFF P                                               (eq. 4)
//! ```
//!
//! - [`FrictionModel::Regularized`]: eq. 5, the straight line through zero for |v| <= v_e that
//!   meets eq. 3 at +-v_e (continuous; spec: v_e = 0.01 m/s), with the piston taken on its slow
//!   manifold where the band is stiff ([`super::creep`], docs/numerics.md "Stiffness");
//! - [`FrictionModel::RegularizedFull`]: the same law with the band integrated in full (the
//!   reference for the creep reduction);
//! - [`FrictionModel::StickSlip`]: exact Coulomb stick-slip through [`crate::hybrid::contact::Contact`]:
//!   static bound F_C C_BF at v = 0 (the breakaway force), kinetic force the magnitude of eq. 3.

use super::params::JetParams;
use crate::error::SolveError;

/// Which friction law the piston tip sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FrictionModel {
    /// The paper's regularisation, eq. 5, with the creep reduction inside a stiff band
    /// ([`super::creep`]: the quasi-steady piston velocity, events at the mode switches).
    #[default]
    Regularized,
    /// Eq. 5 with the band integrated in full (smooth right-hand side, no friction events).
    RegularizedFull,
    /// Exact stick-slip: the tip sticks at v = 0 until |applied force| > F_C C_BF.
    StickSlip,
}

impl FrictionModel {
    /// From the public names "regularized" / "regularized-full" / "stick-slip" (also
    /// "regularised", "regularised-full", "stick_slip").
    pub fn from_name(name: &str) -> Result<Self, SolveError> {
        match name.to_ascii_lowercase().replace('_', "-").as_str() {
            "regularized" | "regularised" => Ok(FrictionModel::Regularized),
            "regularized-full" | "regularised-full" => Ok(FrictionModel::RegularizedFull),
            "stick-slip" | "stickslip" => Ok(FrictionModel::StickSlip),
            other => Err(SolveError::InvalidInput(format!(
                "friction = {other:?} is not a friction model; allowed: 'regularized', 'regularized-full', 'stick-slip'"
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            FrictionModel::Regularized => "regularized",
            FrictionModel::RegularizedFull => "regularized-full",
            FrictionModel::StickSlip => "stick-slip",
        }
    }

    /// Eq. 5's regularised law (with or without the creep reduction)?
    pub fn is_regularized(&self) -> bool {
        matches!(self, FrictionModel::Regularized | FrictionModel::RegularizedFull)
    }
}

/// Coulomb force F_C = F_P + C_CFF P (eq. 4), with P >= 0 (N).
#[inline]
pub fn coulomb_force(p: &JetParams, pressure_pa: f64) -> f64 {
    p.preload_force_N + p.coulomb_pressure_coeff_m2 * pressure_pa.max(0.0)
}

/// Magnitude of eq. 3 at speed |v| (N): F_C (1 + (C_BF - 1) exp(-C_TA |v|)) + C_VF |v|.
#[inline]
pub fn stribeck_magnitude(p: &JetParams, f_c: f64, speed: f64) -> f64 {
    let s = speed.abs();
    f_c * (1.0 + (p.breakaway_ratio - 1.0) * (-p.stribeck_coeff_s_m * s).exp()) + p.viscous_friction_N_s_m * s
}

/// Static (breakaway) bound at v = 0: F_C C_BF (N), the limit of eq. 3 as |v| -> 0.
#[inline]
pub fn static_bound(p: &JetParams, f_c: f64) -> f64 {
    f_c * p.breakaway_ratio
}

/// Eq. 3 with eq. 5 near zero speed (N, opposing v): for |v| <= v_e the straight line
/// F_fr(v_e) v / v_e through zero, which meets eq. 3 at +-v_e.
#[inline]
pub fn regularized_friction(p: &JetParams, f_c: f64, v: f64) -> f64 {
    let ve = p.regularization_speed_m_s;
    if v.abs() > ve {
        v.signum() * stribeck_magnitude(p, f_c, v)
    } else {
        stribeck_magnitude(p, f_c, ve) * v / ve
    }
}

/// Eq. 5's slope inside the band, F_fr(v_e) / v_e (N s/m), at Coulomb force `f_c`.
#[inline]
pub fn band_slope(p: &JetParams, f_c: f64) -> f64 {
    let ve = p.regularization_speed_m_s;
    stribeck_magnitude(p, f_c, ve) / ve
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regularization_is_continuous_and_odd() {
        let p = JetParams::default();
        let fc = coulomb_force(&p, 1e7);
        assert!((fc - (4.0 + 90.0)).abs() < 1e-9);
        let ve = p.regularization_speed_m_s;
        for v in [ve, -ve] {
            let inside = regularized_friction(&p, fc, v * (1.0 - 1e-12));
            let outside = regularized_friction(&p, fc, v * (1.0 + 1e-12));
            assert!((inside - outside).abs() < 1e-6 * fc, "jump at {v}: {inside} vs {outside}");
        }
        assert_eq!(regularized_friction(&p, fc, 0.0), 0.0);
        assert_eq!(regularized_friction(&p, fc, 0.3), -regularized_friction(&p, fc, -0.3));
        // Breakaway at rest, Coulomb + viscous when fast.
        assert!((static_bound(&p, 4.0) - 4.4).abs() < 1e-12);
        assert!((stribeck_magnitude(&p, 4.0, 0.0) - 4.4).abs() < 1e-12);
        let fast = stribeck_magnitude(&p, 4.0, 10.0);
        assert!((fast - (4.0 + 93.6)).abs() < 1e-6);
        // The band's slope is eq. 5's line.
        assert!((band_slope(&p, 4.0) * ve - regularized_friction(&p, 4.0, ve)).abs() < 1e-12);
    }

    #[test]
    fn names() {
        assert_eq!(FrictionModel::from_name("stick_slip").unwrap(), FrictionModel::StickSlip);
        assert_eq!(FrictionModel::from_name("Regularized").unwrap(), FrictionModel::Regularized);
        assert_eq!(FrictionModel::from_name("regularised_full").unwrap(), FrictionModel::RegularizedFull);
        assert_eq!(FrictionModel::RegularizedFull.name(), "regularized-full");
        assert!(FrictionModel::from_name("dry").is_err());
    }
}

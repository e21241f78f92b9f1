//! The orifice law: jet speed and flow from the pressure (paper 000 eq. 8, regularised at
//! vanishing pressure).
//!
//! Eq. 8, v_jet = sqrt(2 P / rho), has an infinite slope at P = 0. Put into eq. 7 it makes the
//! pressure's relaxation rate B_af A_o / (A_p L_f rho v_jet) unbounded as the jet starts or stops
//! (1e6 /s at v_jet = 1 cm/s): an explicit integrator then crawls and its interpolant dips below
//! P = 0 on every step. Physically, at such speeds the orifice flow is not inertial: below a
//! critical Reynolds number it turns laminar, linear in P. The law used here is the smooth blend
//! that hydraulic libraries use for a sharp orifice,
//!
//! ```text
//! v_jet = sqrt(2 / rho) P / (P^2 + p_t^2)^(1/4),   p_t = rho v_t^2 / 2,
//! ```
//!
//! linear below p_t, eq. 8 above it (relative difference (1 + (p_t/P)^2)^(-1/4) - 1, i.e.
//! < 1e-6 for P > 1 kPa at the default). v_t = `laminar_jet_speed_m_s`, default
//! Re_cr nu / (2 r_o) = 12 x 1.0e-6 m^2/s / 192 um = 0.0625 m/s (critical Reynolds number 12 of a
//! sharp orifice, water at 20 C, the paper's orifice), p_t = 1.95 Pa. v_t = 0 is eq. 8 exactly.
//! The flow is Q = A v_jet with the flow area of the orifice effects.

use super::params::JetParams;

/// Jet speed (m/s) at pressure `pressure_pa` (P <= 0: no jet).
#[inline]
pub fn jet_speed(p: &JetParams, pressure_pa: f64) -> f64 {
    if pressure_pa <= 0.0 {
        return 0.0;
    }
    let rho = p.density_kg_m3;
    let vt = p.laminar_jet_speed_m_s;
    if vt == 0.0 {
        return (2.0 * pressure_pa / rho).sqrt();
    }
    let pt = 0.5 * rho * vt * vt;
    // P / (P^2 + p_t^2)^(1/4), scaled by P so that neither square over- or underflows.
    let r = pt / pressure_pa;
    (2.0 * pressure_pa / rho).sqrt() / (1.0 + r * r).sqrt().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq8_above_transition_linear_below() {
        let p = JetParams::default();
        let eq8 = |pr: f64| (2.0 * pr / 1000.0f64).sqrt();
        for pr in [1e3, 1e5, 1.6e7] {
            assert!((jet_speed(&p, pr) / eq8(pr) - 1.0).abs() < 1e-6, "{pr}");
        }
        let pt = 0.5 * 1000.0 * 0.0625f64.powi(2);
        let slope = jet_speed(&p, 1e-6 * pt) / (1e-6 * pt);
        assert!((slope - (2.0 / 1000.0 / pt).sqrt()).abs() < 1e-6 * slope);
        assert_eq!(jet_speed(&p, 0.0), 0.0);
        assert_eq!(jet_speed(&p, -5.0), 0.0);
        let exact = JetParams { laminar_jet_speed_m_s: 0.0, ..p };
        assert_eq!(jet_speed(&exact, 2e6), eq8(2e6));
    }
}

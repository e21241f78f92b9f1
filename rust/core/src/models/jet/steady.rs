//! The steady sliding state under a constant voltage, in closed form (docs/models/jet.md).
//!
//! Coil and tip slide at one speed v with constant current, compression and pressure. Then
//! eq. 7 with P' = 0 gives v = B_af / (B_af + P) (A / A_p) v_jet (A the flow area), eq. 8 gives
//! P = rho v_jet^2 / 2 (inverted numerically for the laminar blend of orifice.rs), the circuit gives I = (V - Bl v) / R, and eqs. 1 + 2 sum to
//!
//! ```text
//! Bl I = P A_p + F_fr(v) + (D_C + D_P) v,   F_fr(v) = F_C (1 + (C_BF - 1) e^(-C_TA v)) + C_VF v
//! ```
//!
//! (eq. 5's line for v <= v_e). One equation in v_jet, solved by bracketing and bisection. The
//! orifice effects enter through A(P); semi-inductance and eddy lag vanish at steady state; with
//! `bl_variation` on Bl changes along the stroke and there is no steady state: Bl0 is used.

use super::drive::check_volts;
use super::effects;
use super::friction;
use super::params::JetParams;
use crate::error::SolveError;

/// The steady sliding state (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyState {
    pub jet_speed_m_s: f64,
    pub pressure_pa: f64,
    /// Common coil and tip speed.
    pub slide_speed_m_s: f64,
    pub current_a: f64,
    /// Tip compression d from the coil's balance F - D_C v = F_tip(d).
    pub tip_compression_m: f64,
    pub flow_m3_s: f64,
}

/// The steady state at constant drive `volts` in [0, [`MAX_ABS_VOLTAGE`](super::drive::MAX_ABS_VOLTAGE)]. At a voltage too low to overcome the
/// breakaway force (Bl V / R <= F_P C_BF) the injector stays at rest: all zero.
pub fn steady_state(p: &JetParams, volts: f64) -> Result<SteadyState, SolveError> {
    p.validate()?;
    // The closed form is for a forward push, bounded like every drive voltage.
    check_volts("steady-state voltage", volts, true)?;
    let rest = SteadyState {
        jet_speed_m_s: 0.0,
        pressure_pa: 0.0,
        slide_speed_m_s: 0.0,
        current_a: volts / p.coil_resistance_ohm,
        tip_compression_m: 0.0,
        flow_m3_s: 0.0,
    };
    let bl = p.force_constant_N_A;
    let breakaway = friction::static_bound(p, friction::coulomb_force(p, 0.0));
    if bl * volts / p.coil_resistance_ohm <= breakaway {
        let f = bl * rest.current_a;
        return Ok(SteadyState { tip_compression_m: effects_compression(p, f), ..rest });
    }
    let b = p.bulk_modulus_Pa;
    // Unknown: the pressure, through its jet speed u. Inverse of the orifice law, monotone.
    let pressure_of = |u: f64| {
        let half_rho = 0.5 * p.density_kg_m3;
        if p.laminar_jet_speed_m_s == 0.0 {
            return half_rho * u * u;
        }
        // v_jet(P) <= sqrt(2 P / rho), and this bound lies above the root for every u.
        let (mut lo, mut hi) = (0.0, 1.01 * half_rho * u * u + 4.0 * half_rho * p.laminar_jet_speed_m_s.powi(2));
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if super::orifice::jet_speed(p, mid) < u {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-15 * hi {
                break;
            }
        }
        0.5 * (lo + hi)
    };
    let state = |u: f64| {
        let pr = pressure_of(u);
        let v = b / (b + pr) * effects::flow_area(p, pr) / p.piston_area_m2 * u;
        let i = (volts - bl * v) / p.coil_resistance_ohm;
        let f_c = friction::coulomb_force(p, pr);
        let f_fr = friction::regularized_friction(p, f_c, v);
        let resid = bl * i - pr * p.piston_area_m2 - f_fr - (p.coil_damping_N_s_m + p.piston_damping_N_s_m) * v;
        (resid, pr, v, i)
    };
    // At u = 0 the residual is Bl V / R > 0 (the friction line is 0 at v = 0); at the jet speed
    // whose pressure alone balances the stall force it is negative.
    let u_hi = (2.0 * (bl * volts / p.coil_resistance_ohm) / (p.piston_area_m2 * p.density_kg_m3)).sqrt() * 1.01;
    // Bracket the largest sign change (the friction hump can add a low-speed root pair).
    let n = 2000;
    let mut lo = 0.0;
    let mut hi = u_hi;
    for j in (0..n).rev() {
        let a = u_hi * j as f64 / n as f64;
        if state(a).0 > 0.0 {
            lo = a;
            hi = u_hi * (j + 1) as f64 / n as f64;
            break;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if state(mid).0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    let u = 0.5 * (lo + hi);
    let (_, pr, v, i) = state(u);
    let f = bl * i - p.coil_damping_N_s_m * v;
    Ok(SteadyState {
        jet_speed_m_s: u,
        pressure_pa: pr,
        slide_speed_m_s: v,
        current_a: i,
        tip_compression_m: effects_compression(p, f),
        flow_m3_s: effects::flow_area(p, pr) * u,
    })
}

/// The compression d >= 0 at which F_tip(d) = f (monotone in d).
fn effects_compression(p: &JetParams, f: f64) -> f64 {
    if p.tip_cubic_stiffness == 0.0 {
        return f / p.tip_stiffness_N_m;
    }
    let mut lo = 0.0;
    let mut hi = f / p.tip_stiffness_N_m;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if effects::tip_force(p, mid) < f {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::jet::drive::Drive;
    use crate::models::jet::friction::FrictionModel;
    use crate::models::jet::model::JetInjector;
    use crate::models::jet::state::*;
    use crate::hybrid::system::System;

    /// The closed form is a fixed point of the model's own right-hand side.
    #[test]
    fn closed_form_is_an_equilibrium_of_the_rhs() {
        for (volts, params) in [
            (304.0, JetParams::default()),
            (150.0, JetParams::default()),
            (
                304.0,
                JetParams {
                    discharge_loss: 0.2,
                    orifice_compliance: 0.02,
                    tip_cubic_stiffness: 1e10,
                    ..Default::default()
                },
            ),
        ] {
            let s = steady_state(&params, volts).unwrap();
            // Sliding, outside eq. 5's band: the full law (a model at rest would start in creep).
            let m = JetInjector::new(params, Drive::step(volts, 1.0).unwrap(), FrictionModel::RegularizedFull).unwrap();
            let x = JetVars {
                current_a: s.current_a,
                coil_pos_m: 0.005 + s.tip_compression_m,
                coil_vel_m_s: s.slide_speed_m_s,
                tip_pos_m: 0.005,
                tip_vel_m_s: s.slide_speed_m_s,
                pressure_pa: s.pressure_pa,
                ..Default::default()
            };
            let d = m.rhs(0.5, &x.to_state());
            let rel = |got: f64, scale: f64| (got / scale).abs();
            assert!(rel(d[CURRENT], volts / params.coil_inductance_H) < 1e-12, "dI/dt {}", d[CURRENT]);
            assert!(rel(d[COIL_VEL], 1e3) < 1e-9 && rel(d[TIP_VEL], 1e5) < 1e-9, "{} {}", d[COIL_VEL], d[TIP_VEL]);
            let dp = d[PRESSURE] * SCALE[PRESSURE];
            assert!(rel(dp, params.bulk_modulus_Pa * s.slide_speed_m_s / params.fluid_length_m) < 1e-12, "dP/dt {dp}");
            assert!((d[DELIVERED] * SCALE[DELIVERED] - s.flow_m3_s).abs() < 1e-12 * s.flow_m3_s);
        }
    }

    #[test]
    fn paper_steady_jet_speed() {
        let s = steady_state(&JetParams::default(), 304.0).unwrap();
        // docs/models/jet.md: ~180 m/s steady at 304 V.
        assert!((s.jet_speed_m_s - 180.0).abs() < 3.0, "{s:?}");
        assert!(s.slide_speed_m_s > 0.4 && s.slide_speed_m_s < 0.7, "{s:?}");
    }

    #[test]
    fn below_breakaway_nothing_slides() {
        let s = steady_state(&JetParams::default(), 3.0).unwrap();
        assert_eq!(s.jet_speed_m_s, 0.0);
        assert!(steady_state(&JetParams::default(), -1.0).is_err());
        let too_high = steady_state(&JetParams::default(), 1e300).unwrap_err();
        assert!(matches!(too_high, SolveError::InvalidInput(m) if m.contains("1e+300 V") && m.contains("[0, 10000] V")));
        assert!(steady_state(&JetParams::default(), crate::models::jet::drive::MAX_ABS_VOLTAGE).is_ok());
    }
}

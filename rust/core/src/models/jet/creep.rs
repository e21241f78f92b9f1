//! The creep reduction of eq. 5's band (docs/numerics.md, "Stiffness"; docs/models/jet.md,
//! "Friction"): the piston taken on its slow manifold while it creeps inside a stiff band.
//!
//! Inside the band |v| <= v_e eq. 2 with eq. 5's straight line reads
//!
//! ```text
//! m_p v' = F_rest - c v,    F_rest = F_tip(d) - P A_p,    c = D_P + F_fr(v_e) / v_e
//! ```
//!
//! (F_fr(v_e) = F_C (1 + (C_BF - 1) exp(-C_TA v_e)) + C_VF v_e by eqs. 3-4, so the viscous term
//! enters c as C_VF), a velocity that relaxes to F_rest / c with the time constant
//! tau_b = m_p / c (4.5e-6 s at the defaults at P = 0, 5e-7 s at 4 MPa, 1e-6 s at the
//! diagnosis set of docs/numerics.md, below 1e-8 s at a heavy preload on a light piston), while
//! the rest of the model moves on 1e-4 s and slower. Where tau_b is below
//! [`CREEP_TIME_CONSTANT_S`] the piston is taken on its slow manifold (Tikhonov's
//! singular-perturbation reduction, first order):
//!
//! ```text
//! v = v_qs = F_rest / c,    dv_qs/dt = (F_tip'(d) (y1' - v_qs) - (A_p + v_qs dc/dP) P') / c
//! ```
//!
//! y2' = v_qs drives the positions and eq. 7; the velocity state carries v_qs (its rate above,
//! the chain rule along the reduced flow) so that every output read from the state (the
//! velocity, eq. 5's friction force, the energy audit) stays that of the reduced motion. The
//! reduction's error is O(tau_b) in time: the creeping motion lags the reduced one by ~tau_b
//! (positions by ~|v| tau_b, velocities by ~tau_b dv_qs/dt), and skipping the fast transient
//! where the piston enters the band moves it by at most ~v_e tau_b.
//!
//! Mode switches (events of [`super::JetInjector`]), with hysteresis so that a switch never
//! lands on the other switch's threshold:
//! - enter when |v| <= v_e, |v_qs| <= [`CREEP_ENTRY_SPEED`] v_e and tau_b <= tau_floor (the
//!   piston entering the band, or the band turning stiff under it); the velocity is set to v_qs
//!   (the fast transient is skipped);
//! - leave when |v_qs| reaches v_e (the band edge) or tau_b reaches [`CREEP_EXIT_FACTOR`]
//!   tau_floor (the band softening as the pressure falls); v stays continuous.

use super::effects;
use super::friction;
use super::model::JetTerms;
use super::params::JetParams;
use super::state::JetVars;

/// The largest band time constant m_p / c taken on the slow manifold (s). DOPRI5's step is
/// stability-limited to ~3.3 tau_b inside the band: with tau_b >= 3e-6 s that is >= 10 us,
/// within a factor of about 2 of the step the rest of the shot takes at rtol 1e-8 (23 us on
/// average at the defaults), so a softer band costs little (measured, docs/numerics.md
/// "Stiffness": a floor of 1e-5 s gives the same step counts within 3 %, with 4 times the median
/// position error). The reduction's position error, (1-3) v_e tau_b, stays below
/// 3 v_e CREEP_EXIT_FACTOR tau_floor ~ 1e-6 m at the largest plausible v_e (0.05 m/s), 20 times
/// below the 0.02 mm bench noise (measured: at most 3.1e-7 m over 48 random plausible sets).
pub const CREEP_TIME_CONSTANT_S: f64 = 3e-6;

/// The band leaves creep when tau_b exceeds this multiple of [`CREEP_TIME_CONSTANT_S`].
pub const CREEP_EXIT_FACTOR: f64 = 2.0;

/// The piston enters creep only while |v_qs| <= this fraction of v_e (it leaves at v_e): the
/// exit function starts clearly below zero after an entry (at 1 it could start at zero and be
/// missed). Not lower: a piston can creep for milliseconds just under v_e (measured: at
/// 0.95 v_e for 4 ms after a pulse, which 0.9 left to the stiff full band).
pub const CREEP_ENTRY_SPEED: f64 = 0.99;

/// The band's slope of one parameter set, c = D_P + F_fr(v_e) / v_e = c_0 + s F_C by eqs. 3-5
/// with c_0 = D_P + C_VF and s = (1 + (C_BF - 1) exp(-C_TA v_e)) / v_e, taken once (the event
/// functions evaluate it at every sample of every step).
#[derive(Clone, Copy, Debug)]
pub struct Band {
    base: f64,
    per_coulomb: f64,
}

impl Band {
    pub fn new(p: &JetParams) -> Self {
        let ve = p.regularization_speed_m_s;
        Band {
            base: p.piston_damping_N_s_m + p.viscous_friction_N_s_m,
            per_coulomb: (1.0 + (p.breakaway_ratio - 1.0) * (-p.stribeck_coeff_s_m * ve).exp()) / ve,
        }
    }

    /// The quasi-steady state at state `x` (whatever its velocity: F_rest and c do not depend
    /// on it). The creep mode runs only without a user force on the piston
    /// (`JetExtraTerms::acts_on_piston`), so F_rest is the tip spring and the pressure alone.
    #[inline]
    pub fn at(&self, p: &JetParams, x: &JetVars) -> QuasiSteady {
        let pressure = x.pressure_pos();
        QuasiSteady {
            rest_force: effects::tip_force(p, x.tip_compression_m()) - pressure * p.piston_area_m2,
            slope: self.base + self.per_coulomb * friction::coulomb_force(p, pressure),
            slope_per_pa: self.per_coulomb * p.coulomb_pressure_coeff_m2,
        }
    }
}

/// The quasi-steady state of the tip in the band at one state.
#[derive(Clone, Copy, Debug)]
pub struct QuasiSteady {
    /// F_rest = F_tip(d) - P A_p (N): the forces on the tip other than damping and friction.
    pub rest_force: f64,
    /// c = D_P + F_fr(v_e) / v_e (N s/m), the band's total damping slope.
    pub slope: f64,
    /// dc/dP (N s/m per Pa) for P > 0.
    pub slope_per_pa: f64,
}

impl QuasiSteady {
    /// At state `x` of a model with parameters `p` ([`Band::at`]).
    pub fn at(p: &JetParams, x: &JetVars) -> Self {
        Band::new(p).at(p, x)
    }

    /// v_qs = F_rest / c (m/s); only meaningful where the band is stiff (c > 0).
    #[inline]
    pub fn velocity(&self) -> f64 {
        self.rest_force / self.slope
    }

    /// The stiffness number tau_floor c / m_p: >= 1 where the band is stiff enough for creep.
    #[inline]
    pub fn stiffness(&self, p: &JetParams) -> f64 {
        CREEP_TIME_CONSTANT_S * self.slope / p.piston_mass_kg
    }

    /// |v_qs| / (fraction v_e) - 1, bounded where c = 0 (there the stiffness decides).
    #[inline]
    fn speed_margin(&self, p: &JetParams, fraction: f64) -> f64 {
        let edge = fraction * p.regularization_speed_m_s * self.slope;
        if edge > 0.0 {
            self.rest_force.abs() / edge - 1.0
        } else {
            1.0
        }
    }

    /// Entry function (falls through zero into the creep region): the largest of
    /// |v| / v_e - 1, |v_qs| / (0.99 v_e) - 1 and 1 - tau_floor / tau_b, at tip velocity `v`.
    #[inline]
    pub fn entry(&self, p: &JetParams, v: f64) -> f64 {
        let band = v.abs() / p.regularization_speed_m_s - 1.0;
        band.max(self.speed_margin(p, CREEP_ENTRY_SPEED)).max(1.0 - self.stiffness(p))
    }

    /// Exit function (rises through zero out of creep): the larger of |v_qs| / v_e - 1 and
    /// 1 - 2 tau_floor / tau_b.
    #[inline]
    pub fn exit(&self, p: &JetParams) -> f64 {
        self.speed_margin(p, 1.0).max(1.0 - CREEP_EXIT_FACTOR * self.stiffness(p))
    }

    /// dv_qs/dt (m/s^2) along the reduced flow: `e` at the state with v = v_qs (its y1' and d),
    /// `pressure_rate` P' there (Pa/s, 0 while P is held at 0).
    #[inline]
    pub fn velocity_rate(&self, p: &JetParams, e: &JetTerms, pressure_rate: f64) -> f64 {
        let v = self.velocity();
        let k = effects::tip_stiffness(p, e.compression);
        (k * (e.x.coil_vel_m_s - v) - (p.piston_area_m2 + v * self.slope_per_pa) * pressure_rate) / self.slope
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_is_eq_5_slope_and_v_qs_is_its_equilibrium() {
        let p = JetParams { piston_damping_N_s_m: 0.3, tip_cubic_stiffness: 2e9, ..JetParams::default() };
        let band = Band::new(&p);
        // Compression 0.02 mm: v_qs inside the band at each of the pressures below.
        let d = 2e-5;
        let x = |pressure_pa: f64| JetVars { coil_pos_m: 1e-3 + d, tip_pos_m: 1e-3, pressure_pa, ..JetVars::default() };
        for pr in [0.0, 1e6, 2e7] {
            let q = band.at(&p, &x(pr));
            let slope = p.piston_damping_N_s_m + friction::band_slope(&p, friction::coulomb_force(&p, pr));
            assert!((q.slope - slope).abs() < 1e-12 * slope, "P {pr}: {} vs {slope}", q.slope);
            // At v_qs eq. 2 with eq. 5's line has no acceleration left.
            let v = q.velocity();
            assert!(v.abs() < p.regularization_speed_m_s, "P {pr}: v_qs {v}");
            let net = effects::tip_force(&p, d) - pr * p.piston_area_m2
                - p.piston_damping_N_s_m * v
                - friction::regularized_friction(&p, friction::coulomb_force(&p, pr), v);
            assert!(net.abs() < 1e-9 * q.rest_force.abs(), "P {pr}: net force {net}");
        }
        // dc/dP, a difference quotient of eq. 4 in P.
        let fd = (band.at(&p, &x(2e6)).slope - band.at(&p, &x(1e6)).slope) / 1e6;
        let q = band.at(&p, &x(1e6));
        assert!((fd - q.slope_per_pa).abs() < 1e-9 * fd, "{fd} vs {}", q.slope_per_pa);
        // Stiffness number and thresholds: tau_floor c / m_p.
        assert!((q.stiffness(&p) - CREEP_TIME_CONSTANT_S * q.slope / p.piston_mass_kg).abs() < 1e-15);
        assert!(q.entry(&p, 0.02) > 0.0, "outside the band");
    }

    #[test]
    fn velocity_rate_is_the_derivative_of_v_qs_along_the_reduced_flow() {
        let p = JetParams { tip_cubic_stiffness: 2e9, preload_force_N: 18.0, ..JetParams::default() };
        let band = Band::new(&p);
        // A state and the rates of d and P the reduced flow gives it (coil moving, pressure rising).
        let x0 = JetVars { coil_pos_m: 1.5e-3, tip_pos_m: 1.0e-3, coil_vel_m_s: 0.3, pressure_pa: 2e6, ..JetVars::default() };
        let q0 = band.at(&p, &x0);
        let v = q0.velocity();
        let dp = 3e9; // Pa/s
        let h = 1e-9;
        let x1 = JetVars {
            coil_pos_m: x0.coil_pos_m + h * x0.coil_vel_m_s,
            tip_pos_m: x0.tip_pos_m + h * v,
            pressure_pa: x0.pressure_pa + h * dp,
            ..x0
        };
        let fd = (band.at(&p, &x1).velocity() - v) / h;
        let e = JetTerms {
            x: JetVars { tip_vel_m_s: v, ..x0 },
            compression: x0.tip_compression_m(),
            ..crate::models::jet::JetInjector::paper_default().unwrap().terms(0.0, &x0.to_state(), 0.0)
        };
        let rate = q0.velocity_rate(&p, &e, dp);
        assert!((rate - fd).abs() < 1e-5 * fd.abs(), "{rate} vs {fd}");
    }
}

//! The effects of docs/effects.md (jet table): physical mechanisms the paper's base model leaves
//! out, each an optional term that is OFF at its null value (the default) and smooth in its
//! parameter there, so that a score test can see it. Plus the hook for user-defined terms.
//!
//! | name | parameter (unit), null, bounds | term | source |
//! | --- | --- | --- | --- |
//! | `semi_inductance` | `semi_inductance_K` (ohm s^0.5), 0, [0, 1] | coil voltage u = sum_k R_k (I - i_k), R_k = K a_k, tau_k i_k' = I - i_k | paper sec. V (future work), loudspeaker literature |
//! | `nonlinear_tip_stiffness` | `tip_cubic_stiffness` (N/m^3), 0, [0, 1e12] | F_tip = K_p d + K_3 d^3 | paper sec. V |
//! | `bl_variation` | `bl_curvature` (N/A/mm^2), 0, [-0.02, 0.02] | Bl(y1) = Bl0 + b_2 (d1 - 10 mm)^2, d1 held in [0, 20] mm | paper sec. II (Bl quadratic in position) |
//! | `orifice_discharge` | `discharge_loss` (-), 0, [0, 0.5] | Q = (1 - l) A_o sqrt(2P/rho) | vena contracta |
//! | `orifice_distension` | `orifice_compliance` (1/MPa), 0, [0, 0.1] | A_o(P) = A_o (1 + c_o P) | paper sec. V (orifice FE work) |
//! | `eddy_current_lag` | `tau_eddy_ms` (ms), 0, [0, 10] | tau_e F' = Bl I - F (state `EDDY_FORCE`; below 1e-3 ms on its slow manifold, [`eddy_force`]) | paper sec. II (eddy losses in the core) |
//!
//! The jet speed stays eq. 8's v_jet = sqrt(2 P / rho) under both orifice effects: the discharge
//! loss narrows the jet (vena contracta), it does not slow it.

use super::params::JetParams;
use super::state::JetVars;

/// `semi_inductance`: the fitted RL ladder that stands for an impedance K (j omega)^0.5.
///
/// The coil's high-frequency impedance rises like omega^n with n ~ 0.5 (paper section V; Wright,
/// "An empirical model for loudspeaker motor impedance", 1990; Leach's LR-2 model is the
/// one-section case). Exponent fixed at n = 0.5. Realisation: two parallel R_k || L_k sections in
/// series with the coil,
///
/// ```text
/// Z_s(s) = K sum_k a_k s tau_k / (1 + s tau_k),   R_k = K a_k,  L_k = R_k tau_k
/// ```
///
/// with (a_k in s^-0.5, tau_k in s) fitted by least squares to (j omega)^0.5 (relative complex
/// error) on omega in [200, 2e4] rad/s (32 Hz - 3.2 kHz: the current rise of the first ~5 ms,
/// where the paper expects the effect). Over that band |Z_s| is within -17 % / +9 % of
/// K omega^0.5 and its phase within 28-62 deg (ideal 45 deg); below the band it is inductive,
/// above it resistive (sum R_k). State: the inductor currents i_k, tau_k i_k' = I - i_k; the
/// section voltages are R_k (I - i_k). Everything scales with K at fixed tau_k, so K = 0 removes
/// the term exactly and the prediction is smooth in K at 0.
pub const SEMI_LADDER: [(f64, f64); 2] = [(23.36, 3.201e-3), (149.6, 7.810e-5)];

/// The ladder's impedance divided by K at angular frequency `omega` (rad/s): (re, im) in
/// ohm / (ohm s^0.5).
pub fn semi_ladder_impedance(omega: f64) -> (f64, f64) {
    let mut re = 0.0;
    let mut im = 0.0;
    for (a, tau) in SEMI_LADDER {
        // a (j w tau) / (1 + j w tau) = a (w^2 tau^2 + j w tau) / (1 + w^2 tau^2)
        let wt = omega * tau;
        let den = 1.0 + wt * wt;
        re += a * wt * wt / den;
        im += a * wt / den;
    }
    (re, im)
}

/// Voltage across the semi-inductance ladder (V) and the ladder currents' derivatives (A/s).
#[inline]
pub fn semi_inductance(p: &JetParams, x: &JetVars) -> (f64, [f64; 2]) {
    let k = p.semi_inductance_K;
    if k == 0.0 {
        return (0.0, [0.0, 0.0]);
    }
    let currents = [x.semi_1_a, x.semi_2_a];
    let mut u = 0.0;
    let mut d = [0.0; 2];
    for (j, (a, tau)) in SEMI_LADDER.iter().enumerate() {
        u += k * a * (x.current_a - currents[j]);
        d[j] = (x.current_a - currents[j]) / tau;
    }
    (u, d)
}

/// Power dissipated in the ladder's resistors (W) and energy stored in its inductors (J).
pub fn semi_inductance_power_energy(p: &JetParams, x: &JetVars) -> (f64, f64) {
    let k = p.semi_inductance_K;
    let currents = [x.semi_1_a, x.semi_2_a];
    let mut loss = 0.0;
    let mut stored = 0.0;
    for (j, (a, tau)) in SEMI_LADDER.iter().enumerate() {
        let r = k * a;
        let i_r = x.current_a - currents[j];
        loss += r * i_r * i_r;
        stored += 0.5 * r * tau * currents[j] * currents[j];
    }
    (loss, stored)
}

/// `bl_variation`: Bl(y1) = Bl0 + b_2 (d1 - 10 mm)^2 with d1 the coil displacement from its start
/// in mm and b_2 = `bl_curvature` in N/A/mm^2 (docs/effects.md). Null b_2 = 0: Bl = Bl0.
/// The quadratic describes the measured stroke, d1 in [0, 20] mm (centred on 10 mm); outside it
/// Bl is held at its end value, so that a coil driven far out of the gap does not see a force
/// constant growing without bound (positive feedback). The same Bl(y1) sets the force Bl I and
/// the back-emf Bl y1', so the motor conserves energy.
#[inline]
pub fn force_constant(p: &JetParams, coil_pos_m: f64) -> f64 {
    if p.bl_curvature == 0.0 {
        return p.force_constant_N_A;
    }
    let dx_mm = (coil_pos_m * 1e3).clamp(0.0, BL_STROKE_MM) - 0.5 * BL_STROKE_MM;
    p.force_constant_N_A + p.bl_curvature * dx_mm * dx_mm
}

/// The stroke over which `bl_variation`'s quadratic holds (mm).
pub const BL_STROKE_MM: f64 = 20.0;

/// `nonlinear_tip_stiffness`: the tip spring force F_tip = K_p d + K_3 d^3 (N) at compression
/// d (m); acts in tension too (spec: the piston is coupled to the coil). Null K_3 = 0.
#[inline]
pub fn tip_force(p: &JetParams, d: f64) -> f64 {
    p.tip_stiffness_N_m * d + p.tip_cubic_stiffness * d * d * d
}

/// Tangent stiffness of the tip spring dF_tip/dd = K_p + 3 K_3 d^2 (N/m) at compression d (m).
#[inline]
pub fn tip_stiffness(p: &JetParams, d: f64) -> f64 {
    p.tip_stiffness_N_m + 3.0 * p.tip_cubic_stiffness * d * d
}

/// Elastic energy of the tip spring (J): K_p d^2 / 2 + K_3 d^4 / 4.
pub fn tip_energy(p: &JetParams, d: f64) -> f64 {
    0.5 * p.tip_stiffness_N_m * d * d + 0.25 * p.tip_cubic_stiffness * d * d * d * d
}

/// The orifice's flow area (m^2) at pressure `p_pa` >= 0, with `orifice_discharge` and
/// `orifice_distension`: A = (1 - l) A_o (1 + c_o P / 1 MPa). Null l = c_o = 0: A = A_o.
#[inline]
pub fn flow_area(p: &JetParams, p_pa: f64) -> f64 {
    p.orifice_area_m2() * (1.0 - p.discharge_loss) * (1.0 + p.orifice_compliance * p_pa * 1e-6)
}

/// `eddy_current_lag` time constant in seconds (0 = off).
#[inline]
pub fn eddy_tau_s(p: &JetParams) -> f64 {
    p.tau_eddy_ms * 1e-3
}

/// The shortest `eddy_current_lag` integrated as a state (ms). A shorter lag relaxes far faster
/// than anything else moves, so its state would be stiff: DOPRI5 needs ~1/tau steps (1e7 at
/// 1e-6 ms). Below this the force is taken on its slow manifold instead ([`eddy_force`]).
pub const EDDY_STATE_MIN_TAU_MS: f64 = 1e-3;

/// Does the eddy-current lag run as its own state (tau_e >= [`EDDY_STATE_MIN_TAU_MS`])?
#[inline]
pub fn eddy_lag_is_a_state(p: &JetParams) -> bool {
    p.tau_eddy_ms >= EDDY_STATE_MIN_TAU_MS
}

/// The motor force (N): the lagged state F with a lag of at least [`EDDY_STATE_MIN_TAU_MS`];
/// below it, tau_e F' = Bl I - F on its slow manifold to first order in tau_e,
/// F = Bl I - tau_e d(Bl I)/dt (the rest is O(tau_e^2): 1e-6 of the force at the threshold);
/// Bl I without the lag. `current_rate` is dI/dt (A/s).
#[inline]
pub fn eddy_force(p: &JetParams, x: &JetVars, bl: f64, current_rate: f64) -> f64 {
    if eddy_lag_is_a_state(p) {
        return x.eddy_force_n;
    }
    let tau = eddy_tau_s(p);
    if tau == 0.0 {
        return bl * x.current_a;
    }
    bl * x.current_a - tau * (bl * current_rate + force_constant_rate(p, x.coil_pos_m, x.coil_vel_m_s) * x.current_a)
}

/// dBl/dt (N/A/s) of `bl_variation` for the coil at `coil_pos_m` moving at `coil_vel_m_s`.
#[inline]
pub fn force_constant_rate(p: &JetParams, coil_pos_m: f64, coil_vel_m_s: f64) -> f64 {
    let d_mm = coil_pos_m * 1e3;
    if p.bl_curvature == 0.0 || !(0.0..=BL_STROKE_MM).contains(&d_mm) {
        return 0.0; // held at its end values outside the stroke
    }
    2.0 * p.bl_curvature * (d_mm - 0.5 * BL_STROKE_MM) * coil_vel_m_s * 1e3
}

/// User-defined terms in the model's slots, evaluated inside the right-hand side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtraTerms {
    /// Added to the forces on the piston tip, eq. 2 (N, positive = into the ampoule).
    pub piston_force_n: f64,
    /// Added to the forces on the coil, eq. 1 (N).
    pub coil_force_n: f64,
    /// Added to the drive voltage in the coil circuit (V).
    pub coil_voltage_v: f64,
    /// Multiplies the orifice flow (-); values below 0 count as 0.
    pub flow_area_factor: f64,
}

impl Default for ExtraTerms {
    /// No extra term: 0 N, 0 N, 0 V, factor 1.
    fn default() -> Self {
        ExtraTerms { piston_force_n: 0.0, coil_force_n: 0.0, coil_voltage_v: 0.0, flow_area_factor: 1.0 }
    }
}

/// The hook for user-defined effects (docs/effects.md, "What a user-defined effect is"): one call
/// per right-hand-side evaluation with the time (s), the state in SI and the drive voltage (V).
/// The energy audit counts the extra forces' and voltage's work as input.
pub trait JetExtraTerms {
    fn terms(&self, t: f64, x: &JetVars, drive_voltage: f64) -> ExtraTerms;

    /// Can `piston_force_n` be non-zero? The creep reduction ([`super::creep`]) needs the time
    /// derivative of the forces on the tip, which a user term does not give: with a piston
    /// force the band is integrated in full.
    fn acts_on_piston(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ladder_follows_sqrt_omega_over_its_band() {
        let mut worst: f64 = 0.0;
        for i in 0..=40 {
            let w = 200.0 * 100f64.powf(i as f64 / 40.0);
            let (re, im) = semi_ladder_impedance(w);
            let ratio = (re * re + im * im).sqrt() / w.sqrt();
            let phase = im.atan2(re).to_degrees();
            assert!((0.80..=1.12).contains(&ratio), "omega {w}: |Z|/(K w^0.5) = {ratio}");
            assert!((25.0..=65.0).contains(&phase), "omega {w}: phase {phase} deg");
            worst = worst.max((ratio - 1.0).abs());
        }
        assert!(worst > 0.05, "the fit is not exact; the documented error bound should be visible");
        // Inductive far below the band, resistive far above.
        let (re, im) = semi_ladder_impedance(1.0);
        assert!(im > 100.0 * re);
        let (re, im) = semi_ladder_impedance(1e8);
        assert!(re > 100.0 * im);
    }

    #[test]
    fn effects_are_off_at_null() {
        let p = JetParams::default();
        let x = JetVars { current_a: 20.0, coil_pos_m: 0.004, semi_1_a: 3.0, ..Default::default() };
        assert_eq!(semi_inductance(&p, &x), (0.0, [0.0, 0.0]));
        assert_eq!(force_constant(&p, 0.004), p.force_constant_N_A);
        assert_eq!(tip_force(&p, 1e-3), 100.0);
        let q = JetParams { tip_cubic_stiffness: 2e9, ..p };
        let fd = (tip_force(&q, 1.5e-3 + 1e-9) - tip_force(&q, 1.5e-3 - 1e-9)) / 2e-9;
        assert!((tip_stiffness(&q, 1.5e-3) - fd).abs() < 1e-6 * fd);
        assert_eq!(flow_area(&p, 2e7), p.orifice_area_m2());
        let q = JetParams { bl_curvature: 0.01, ..p };
        assert!((force_constant(&q, 0.0) - (8.98 + 1.0)).abs() < 1e-12);
        assert!((force_constant(&q, 0.010) - 8.98).abs() < 1e-12);
        assert_eq!(force_constant(&q, -0.5), force_constant(&q, 0.0));
        assert_eq!(force_constant(&q, 0.5), force_constant(&q, 0.020));
        let q = JetParams { discharge_loss: 0.2, orifice_compliance: 0.01, ..p };
        assert!((flow_area(&q, 10e6) / p.orifice_area_m2() - 0.8 * 1.1).abs() < 1e-12);
    }
}

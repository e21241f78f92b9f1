//! The jet injector's state vector: layout, solver units, and an SI view of it.
//!
//! The state holds quantities that differ by 14 orders of magnitude in SI (pressure ~1e7 Pa,
//! delivered volume ~1e-7 m^3), while the integrator's error norm takes one absolute tolerance
//! for all components. The solver therefore sees each component in a unit where it is O(1-100)
//! (A, mm, m/s, MPa, uL, N); everything outside [`JetInjector`](super::JetInjector)'s
//! right-hand side works in SI through [`JetVars`].
//!
//! Components that belong to an effect that is off keep a zero derivative (and stay at zero).

use crate::hybrid::system::State;

/// Number of state components.
pub const JET_N: usize = 10;

/// The jet injector's state in solver units (see [`SCALE`]).
pub type JetState = State<JET_N>;

/// Coil current I (A).
pub const CURRENT: usize = 0;
/// Coil displacement from its start, y1 - y1(0) (mm in the state).
pub const COIL_POS: usize = 1;
/// Coil velocity y1' (m/s).
pub const COIL_VEL: usize = 2;
/// Piston-tip advance into the ampoule, y2 (mm in the state; y2(0) = 0).
pub const TIP_POS: usize = 3;
/// Piston-tip velocity y2' (m/s).
pub const TIP_VEL: usize = 4;
/// Fluid pressure P (MPa in the state).
pub const PRESSURE: usize = 5;
/// Delivered volume, the integral of the orifice flow (uL in the state).
pub const DELIVERED: usize = 6;
/// Lagged motor force of `eddy_current_lag` (N); zero while the effect is off.
pub const EDDY_FORCE: usize = 7;
/// Current in the inductor of the first `semi_inductance` ladder section (A).
pub const SEMI_1: usize = 8;
/// Current in the inductor of the second `semi_inductance` ladder section (A).
pub const SEMI_2: usize = 9;

/// SI value of one solver unit of each component: SI = state * SCALE.
pub const SCALE: [f64; JET_N] = [1.0, 1e-3, 1.0, 1e-3, 1.0, 1e6, 1e-9, 1.0, 1.0, 1.0];

/// Names of the components (SI meaning), in state order.
pub const STATE_NAMES: [&str; JET_N] = [
    "current_A",
    "coil_position_m",
    "coil_velocity_m_s",
    "tip_position_m",
    "tip_velocity_m_s",
    "pressure_Pa",
    "delivered_volume_m3",
    "eddy_force_N",
    "semi_current_1_A",
    "semi_current_2_A",
];

/// The state in SI units with names.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JetVars {
    pub current_a: f64,
    /// Coil displacement from its start (m).
    pub coil_pos_m: f64,
    pub coil_vel_m_s: f64,
    /// Tip advance into the ampoule (m).
    pub tip_pos_m: f64,
    pub tip_vel_m_s: f64,
    /// Fluid pressure (Pa); never negative on an accepted step.
    pub pressure_pa: f64,
    pub delivered_m3: f64,
    pub eddy_force_n: f64,
    pub semi_1_a: f64,
    pub semi_2_a: f64,
}

impl JetVars {
    /// Read a state in solver units.
    #[inline]
    pub fn from_state(y: &JetState) -> Self {
        JetVars {
            current_a: y[CURRENT],
            coil_pos_m: y[COIL_POS] * SCALE[COIL_POS],
            coil_vel_m_s: y[COIL_VEL],
            tip_pos_m: y[TIP_POS] * SCALE[TIP_POS],
            tip_vel_m_s: y[TIP_VEL],
            pressure_pa: y[PRESSURE] * SCALE[PRESSURE],
            delivered_m3: y[DELIVERED] * SCALE[DELIVERED],
            eddy_force_n: y[EDDY_FORCE],
            semi_1_a: y[SEMI_1],
            semi_2_a: y[SEMI_2],
        }
    }

    /// Write as a state in solver units.
    pub fn to_state(&self) -> JetState {
        let si = [
            self.current_a,
            self.coil_pos_m,
            self.coil_vel_m_s,
            self.tip_pos_m,
            self.tip_vel_m_s,
            self.pressure_pa,
            self.delivered_m3,
            self.eddy_force_n,
            self.semi_1_a,
            self.semi_2_a,
        ];
        JetState::from_fn(|i, _| si[i] / SCALE[i])
    }

    /// Tip compression d = y1 + L_p - y2 (docs/models/jet.md). The spring starts relaxed,
    /// y1(0) = y2(0) - L_p, so d = (coil displacement) - (tip advance) and L_p cancels.
    #[inline]
    pub fn tip_compression_m(&self) -> f64 {
        self.coil_pos_m - self.tip_pos_m
    }

    /// The pressure as the fluid laws see it: P+ = max(P, 0) (trial stages of a step that
    /// crosses P = 0 may carry a slightly negative value before the event sets it to zero).
    #[inline]
    pub fn pressure_pos(&self) -> f64 {
        self.pressure_pa.max(0.0)
    }
}

/// Convert a derivative in SI (d/dt of each SI component) into solver units.
#[inline]
pub fn derivative_to_state(si: [f64; JET_N]) -> JetState {
    JetState::from_fn(|i, _| si[i] / SCALE[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn si_round_trip() {
        let x = JetVars {
            current_a: 36.0,
            coil_pos_m: 0.013,
            coil_vel_m_s: 0.5,
            tip_pos_m: 0.010,
            tip_vel_m_s: 0.49,
            pressure_pa: 1.6e7,
            delivered_m3: 1.2e-7,
            eddy_force_n: 300.0,
            semi_1_a: 30.0,
            semi_2_a: 20.0,
        };
        let y = x.to_state();
        assert!((y[PRESSURE] - 16.0).abs() < 1e-12);
        assert!((y[DELIVERED] - 120.0).abs() < 1e-9);
        let back = JetVars::from_state(&y);
        assert!((back.pressure_pa - x.pressure_pa).abs() < 1e-6);
        assert!((back.delivered_m3 - x.delivered_m3).abs() < 1e-20);
        assert!((back.tip_compression_m() - 0.003).abs() < 1e-15);
    }
}

//! The drive voltage V(t): any piecewise-linear waveform, with its breakpoints as time events.
//!
//! Paper 000 (section IV): "voltage waveforms of arbitrary form can be applied to the model".
//! Two constructors:
//! - [`Drive::step`]: `volts` on [0, duration), 0 after (the paper's 304 V / 25 ms test);
//! - [`Drive::samples`]: a sampled trace (times strictly increasing), linearly interpolated and
//!   held at its end values outside its span (numpy.interp's convention).
//!
//! Both become a list of linear pieces. The model keeps the index of the piece it is on and
//! switches only at a time event (the integrator lands exactly on every breakpoint), so each
//! step sees one smooth linear V(t): the last Runge-Kutta stage of the step that ends at a
//! breakpoint is evaluated on the piece the step belongs to, not on the next one.

use crate::error::{short, SolveError};
use std::sync::Arc;

/// Largest |V| accepted (V), for a step, a trace sample and the steady state alike. Guards
/// against unit mistakes (mV or uV passed as V); the paper's injector runs at 304 V.
pub const MAX_ABS_VOLTAGE: f64 = 1.0e4;

/// One linear piece: V(t) = v0 + slope (t - t0), starting at t0 (the first piece starts at -inf).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Piece {
    t0: f64,
    v0: f64,
    slope: f64,
}

/// A piecewise-linear drive voltage.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    pieces: Arc<[Piece]>,
    kind: DriveKind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum DriveKind {
    Step,
    Samples,
}

/// Check a drive voltage against [`MAX_ABS_VOLTAGE`] (`forward_only`: no negative voltage).
pub fn check_volts(name: &str, v: f64, forward_only: bool) -> Result<f64, SolveError> {
    let lo = if forward_only { 0.0 } else { -MAX_ABS_VOLTAGE };
    if v.is_finite() && (lo..=MAX_ABS_VOLTAGE).contains(&v) {
        Ok(v)
    } else {
        Err(SolveError::InvalidInput(format!(
            "{name} = {} V is outside the allowed range [{}, {}] V",
            short(v),
            short(lo),
            short(MAX_ABS_VOLTAGE)
        )))
    }
}

impl Drive {
    /// A step of `volts` on [0, `duration_s`), zero before and after. The step end is a time event.
    pub fn step(volts: f64, duration_s: f64) -> Result<Self, SolveError> {
        check_volts("step voltage", volts, false)?;
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(SolveError::InvalidInput(format!(
                "step duration = {} s is outside the allowed range [0, inf)",
                short(duration_s)
            )));
        }
        let pieces = vec![
            Piece { t0: f64::NEG_INFINITY, v0: 0.0, slope: 0.0 },
            Piece { t0: 0.0, v0: volts, slope: 0.0 },
            Piece { t0: duration_s, v0: 0.0, slope: 0.0 },
        ];
        Ok(Drive { pieces: pieces.into(), kind: DriveKind::Step })
    }

    /// Zero volts for ever.
    pub fn zero() -> Self {
        Drive { pieces: vec![Piece { t0: f64::NEG_INFINITY, v0: 0.0, slope: 0.0 }].into(), kind: DriveKind::Samples }
    }

    /// A sampled trace (`times_s` strictly increasing, same length as `volts`, at least one
    /// sample), linearly interpolated between samples and held constant outside them. Every
    /// sample time is a time event.
    pub fn samples(times_s: &[f64], volts: &[f64]) -> Result<Self, SolveError> {
        if times_s.len() != volts.len() {
            return Err(SolveError::InvalidInput(format!(
                "voltage trace: {} times but {} voltages; they must have the same length",
                times_s.len(),
                volts.len()
            )));
        }
        if times_s.is_empty() {
            return Err(SolveError::InvalidInput("voltage trace is empty; it needs at least one sample".into()));
        }
        for (i, (&t, &v)) in times_s.iter().zip(volts).enumerate() {
            if !t.is_finite() {
                return Err(SolveError::InvalidInput(format!(
                    "voltage trace time[{i}] = {} s is not a finite number",
                    short(t)
                )));
            }
            check_volts(&format!("voltage trace volts[{i}]"), v, false)?;
            if i > 0 && t <= times_s[i - 1] {
                return Err(SolveError::InvalidInput(format!(
                    "voltage trace times must be strictly increasing: time[{i}] = {} s <= time[{}] = {} s",
                    short(t),
                    i - 1,
                    short(times_s[i - 1])
                )));
            }
        }
        let n = times_s.len();
        let mut pieces = Vec::with_capacity(n + 1);
        pieces.push(Piece { t0: f64::NEG_INFINITY, v0: volts[0], slope: 0.0 });
        for i in 0..n - 1 {
            let slope = (volts[i + 1] - volts[i]) / (times_s[i + 1] - times_s[i]);
            pieces.push(Piece { t0: times_s[i], v0: volts[i], slope });
        }
        pieces.push(Piece { t0: times_s[n - 1], v0: volts[n - 1], slope: 0.0 });
        Ok(Drive { pieces: pieces.into(), kind: DriveKind::Samples })
    }

    /// Index of the piece in force at `t` (right-continuous: at a breakpoint, the new piece).
    #[inline]
    pub fn piece_at(&self, t: f64) -> usize {
        // pieces[0].t0 = -inf <= t for every t, so the count is >= 1.
        self.pieces.partition_point(|p| p.t0 <= t).saturating_sub(1)
    }

    /// V(t) on piece `k`, extended beyond the piece's ends by its own line.
    #[inline]
    pub fn voltage_on(&self, k: usize, t: f64) -> f64 {
        match self.pieces.get(k) {
            Some(p) if p.slope != 0.0 => p.v0 + p.slope * (t - p.t0),
            Some(p) => p.v0,
            None => 0.0,
        }
    }

    /// V(t) (right-continuous at breakpoints).
    #[inline]
    pub fn voltage(&self, t: f64) -> f64 {
        self.voltage_on(self.piece_at(t), t)
    }

    /// The first breakpoint strictly after `t`.
    #[inline]
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.pieces.get(self.piece_at(t) + 1).map(|p| p.t0)
    }

    /// The label of the time event at breakpoint `t`.
    pub fn breakpoint_label(&self, t: f64) -> &'static str {
        match self.kind {
            DriveKind::Step if t == 0.0 => "pulse_start",
            DriveKind::Step => "pulse_end",
            DriveKind::Samples => "voltage_breakpoint",
        }
    }

    /// The pulse: the span where V(t) is not zero, clipped to [t_start, t_end]. `None` when the
    /// voltage is zero throughout. A step's pulse is [0, duration].
    pub fn pulse_window(&self, t_start: f64, t_end: f64) -> Option<(f64, f64)> {
        let nonzero = |p: &Piece| p.v0 != 0.0 || p.slope != 0.0;
        let first = self.pieces.iter().position(nonzero)?;
        let last = self.pieces.iter().rposition(nonzero)?;
        let start = self.pieces[first].t0;
        let end = self.pieces.get(last + 1).map_or(f64::INFINITY, |p| p.t0);
        let (a, b) = (start.max(t_start), end.min(t_end));
        if b > a {
            Some((a, b))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_pieces_and_breakpoints() {
        let d = Drive::step(304.0, 0.025).unwrap();
        assert_eq!(d.voltage(-1.0), 0.0);
        assert_eq!(d.voltage(0.0), 304.0);
        assert_eq!(d.voltage(0.0249), 304.0);
        assert_eq!(d.voltage(0.025), 0.0);
        assert_eq!(d.next_breakpoint(0.0), Some(0.025));
        assert_eq!(d.next_breakpoint(0.025), None);
        // The on-piece value at the end of the pulse stays the pulse's value.
        let k = d.piece_at(0.01);
        assert_eq!(d.voltage_on(k, 0.025), 304.0);
        assert_eq!(d.breakpoint_label(0.025), "pulse_end");
        assert_eq!(d.pulse_window(0.0, 0.04), Some((0.0, 0.025)));
        assert_eq!(Drive::step(0.0, 0.025).unwrap().pulse_window(0.0, 1.0), None);
    }

    #[test]
    fn samples_interpolate_and_hold() {
        let d = Drive::samples(&[0.001, 0.002, 0.004], &[0.0, 100.0, 0.0]).unwrap();
        assert_eq!(d.voltage(0.0), 0.0);
        assert!((d.voltage(0.0015) - 50.0).abs() < 1e-9);
        assert!((d.voltage(0.003) - 50.0).abs() < 1e-9);
        assert_eq!(d.voltage(0.01), 0.0);
        assert_eq!(d.next_breakpoint(0.0), Some(0.001));
        assert_eq!(d.next_breakpoint(0.001), Some(0.002));
        assert_eq!(d.next_breakpoint(0.0039), Some(0.004));
        assert_eq!(d.next_breakpoint(0.004), None);
        assert_eq!(d.pulse_window(0.0, 1.0), Some((0.001, 0.004)));
        let held = Drive::samples(&[0.0, 0.01], &[200.0, 200.0]).unwrap();
        assert_eq!(held.pulse_window(0.0, 0.03), Some((0.0, 0.03)));
    }

    #[test]
    fn bad_traces_are_rejected_with_reasons() {
        let msg = |r: Result<Drive, SolveError>| match r {
            Err(SolveError::InvalidInput(m)) => m,
            other => panic!("expected InvalidInput, got {other:?}"),
        };
        assert!(msg(Drive::samples(&[0.0, 0.0], &[1.0, 2.0])).contains("strictly increasing"));
        assert!(msg(Drive::samples(&[0.0, 1.0], &[1.0])).contains("same length"));
        assert!(msg(Drive::samples(&[], &[])).contains("at least one"));
        assert!(msg(Drive::samples(&[0.0, f64::NAN], &[1.0, 2.0])).contains("time[1]"));
        assert!(msg(Drive::step(f64::NAN, 0.01)).contains("step voltage"));
        assert!(msg(Drive::step(3e4, 0.01)).contains("allowed range"));
        assert!(msg(Drive::step(300.0, -1.0)).contains("duration"));
    }
}

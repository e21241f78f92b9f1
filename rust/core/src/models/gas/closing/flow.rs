//! The flow over a flight (paper 001, eq. 16): the integral of the flow-area factor X, or
//! min(1, X / (1 - s)) with `lift_saturated_flow`, split at X = 1 - s, and the report of a flight
//! to an observer that records steps.

use super::super::model::{idx, ClosingLaw};
use super::flight::{FlightPath, Point};
use super::TRACE_STEP;
use crate::hybrid::system::{Observer, State};

/// The flow-area law on one piece of a flight (eq. 16).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Area {
    /// a = gain X
    Lift(f64),
    /// a = 1 (`lift_saturated_flow` above 1 - s)
    Full,
}

impl Area {
    /// The area integral from `a` to `b` on this law.
    #[inline]
    pub fn integral<F: FlightPath>(self, fl: &F, a: &Point, b: &Point) -> f64 {
        match self {
            Area::Lift(g) => g * (fl.integral(b) - fl.integral(a)),
            Area::Full => b.t - a.t,
        }
    }
}

/// Split a flight's monotone intervals (consecutive `pts`) into pieces of one area law: at the
/// crossing of X = 1 - s with `lift_saturated_flow` (at most one per monotone interval).
#[inline(always)]
pub(super) fn for_each_piece<F: FlightPath>(fl: &F, pts: &[Point], law: &ClosingLaw, mut f: impl FnMut(Point, Point, Area)) {
    let lift = Area::Lift(law.area_gain);
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        match law.saturation {
            None => f(a, b, lift),
            Some(ls) => {
                let (above_a, above_b) = (a.x > ls, b.x > ls);
                if above_a == above_b {
                    f(a, b, if above_a { Area::Full } else { lift });
                } else {
                    let c = fl.crossing(ls, a, b);
                    let (first, second) = if above_a { (Area::Full, lift) } else { (lift, Area::Full) };
                    f(a, c, first);
                    f(c, b, second);
                }
            }
        }
    }
}

/// Report the piece [a, b] (one area law) to an observer in sub-steps of at most
/// [`TRACE_STEP`], with the closed form as interpolant. `q_a`, `q_b` (>= q_a) are the flow state
/// at a and b; `coil` sets the coil's states (current, lagged force) of a reported state at a
/// local time (a no-op when they are constant). Reported lifts are clipped to [0, 1] and
/// reported flow states kept within [q_a, q_b] and non-decreasing from one sub-step end to the
/// next (rounding, see the module docs of [`super`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn report<O: Observer<6>, F: FlightPath>(
    obs: &mut O,
    fl: &F,
    coil: &impl Fn(f64, &mut State<6>),
    t_flight: f64,
    y: &State<6>,
    a: Point,
    b: Point,
    area: Area,
    q_a: f64,
    q_b: f64,
) {
    let n = ((b.t - a.t) / TRACE_STEP).ceil().max(1.0) as usize;
    // max/min, not clamp: f64::clamp panics on a NaN bound and keeps a NaN value.
    #[allow(clippy::manual_clamp)]
    let state = |tau: f64, q_lo: f64, q_hi: f64| -> State<6> {
        let tau = tau.max(a.t).min(b.t);
        let p = if tau == b.t { b } else { fl.at(tau) };
        let mut s = *y;
        s[idx::LIFT] = p.x.max(0.0).min(1.0);
        s[idx::VELOCITY] = p.v;
        s[idx::FLOW_INTEGRAL] = (q_a + area.integral(fl, &a, &p)).max(q_lo).min(q_hi);
        coil(tau, &mut s);
        s
    };
    let mut q_lo = q_a;
    for j in 1..=n {
        let ta = a.t + (b.t - a.t) * ((j - 1) as f64 / n as f64);
        let tb = if j == n { b.t } else { a.t + (b.t - a.t) * (j as f64 / n as f64) };
        let q_hi = if j == n { q_b } else { state(tb, q_lo, q_b)[idx::FLOW_INTEGRAL] };
        obs.step(t_flight + ta, t_flight + tb, &|tg: f64| state(tg - t_flight, q_lo, q_hi));
        q_lo = q_hi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use super::super::super::model::FlightSlots;
    use super::super::flight::{walk, Flight};
    use super::super::oscillator::Oscillator;

    /// The flow of a saturated flight (split at X = 1 - s) against Simpson's rule on
    /// min(1, X / (1 - s)) of the same closed form, over a drop from the lift stop to the seat.
    #[test]
    fn saturated_flow_of_a_flight_is_its_clipped_integral() {
        let sat = 0.3;
        let law = ClosingLaw { zeta: 0.05, k: 1.0, c0: -12.075, g4: 1.7, saturation: Some(1.0 - sat), area_gain: 1.0 / (1.0 - sat), drive: None };
        let fl = Flight::new(Oscillator::new(law.zeta, law.k), law.c0 + law.g4, 1.0, 0.0);
        let slots = FlightSlots { seat: Some(0), lift_stop: Some(1), velocity_zero: Some(2) };
        let mut pts = Vec::new();
        assert_eq!(walk(&fl, &slots, 100.0, &mut pts), Some(0));
        let mut got = 0.0;
        let mut n_pieces = 0;
        for_each_piece(&fl, &pts, &law, |a, b, area| {
            got += area.integral(&fl, &a, &b);
            n_pieces += 1;
        });
        assert_eq!(n_pieces, 2);
        let te = pts[pts.len() - 1].t;
        let n = 200_000;
        let h = te / n as f64;
        let a = |t: f64| (fl.at(t).x / (1.0 - sat)).min(1.0);
        let mut sum = a(0.0) + a(te);
        for j in 1..n {
            sum += a(j as f64 * h) * if j % 2 == 1 { 4.0 } else { 2.0 };
        }
        // Simpson across the kink is second order there: h^2 ~ 1e-11.
        assert!((got - sum * h / 3.0).abs() < 1e-10, "{got} vs {}", sum * h / 3.0);
    }
}

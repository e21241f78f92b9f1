//! A flight under a constant force: the closed-form solution of X'' + 2 zeta X' + k X = C
//! (paper 001, eq. 10 after the pulse with I = 0; module docs of [`super`]), its Taylor series near
//! the start, its flow integral, its turns in closed form, and the walk over its monotone
//! intervals to the first event.

use super::super::model::FlightSlots;
use super::oscillator::{Damping, Oscillator, INV_FACTORIAL, SERIES_TERMS};
use std::f64::consts::PI;

/// A point of a flight: local time (from the flight's start), lift, velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub t: f64,
    pub x: f64,
    pub v: f64,
}

/// X(t) and X'(t) of the Taylor polynomial X = sum_n c_n t^n (Horner), near a flight's start
/// where the closed form cancels (flights under a constant and under a decaying force alike).
#[inline]
pub(super) fn taylor_point(c: &[f64; SERIES_TERMS], t: f64) -> Point {
    let mut x = c[SERIES_TERMS - 1];
    let mut v = (SERIES_TERMS - 1) as f64 * c[SERIES_TERMS - 1];
    // (Plain multiply-adds: `mul_add` is a library call without the FMA target feature.)
    for n in (1..SERIES_TERMS - 1).rev() {
        x = x * t + c[n];
        v = v * t + n as f64 * c[n];
    }
    Point { t, x: x * t + c[0], v }
}

/// What the flow over a flight and its report need, for a flight under a constant force
/// ([`Flight`]) and under a decaying one ([`super::forced::ForcedFlight`]).
pub(super) trait FlightPath {
    /// X and X' at local time `t`.
    fn at(&self, t: f64) -> Point;
    /// The integral of X over [0, e.t].
    fn integral(&self, e: &Point) -> f64;
    /// The crossing of X = `level` in the monotone bracket [a, b] (a before the level, b at or
    /// past it), to machine precision.
    fn crossing(&self, level: f64, a: Point, b: Point) -> Point;
}

impl FlightPath for Flight {
    #[inline]
    fn at(&self, t: f64) -> Point {
        Flight::at(self, t)
    }
    #[inline]
    fn integral(&self, e: &Point) -> f64 {
        Flight::integral(self, e)
    }
    #[inline]
    fn crossing(&self, level: f64, a: Point, b: Point) -> Point {
        Flight::crossing(self, level, a, b)
    }
}

/// One flight: the closed-form solution from (X0, V0) at local time 0 under a constant C.
///
/// Near its start a flight is evaluated from its Taylor series instead, X(t) = sum x_n t^n / n!
/// with x_0 = X0, x_1 = V0, x_2 = C - k X0 - 2 zeta V0 and x_(n+2) = -2 zeta x_(n+1) - k x_n (the
/// ODE differentiated): the same function, cheaper than exp and sin / cos, and more accurate
/// close to a stop (it adds small terms to X0 instead of cancelling X_p against Y(t)). Most
/// flights of a bounce cascade are short enough for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flight {
    osc: Oscillator,
    xp: f64,
    x0: f64,
    v0: f64,
    y0: f64,
    /// Taylor coefficients x_n / n!
    coef: [f64; SERIES_TERMS],
    /// The series holds on [0, t_series].
    t_series: f64,
}

impl Flight {
    pub fn new(osc: Oscillator, c: f64, x0: f64, v0: f64) -> Self {
        let xp = c / osc.k;
        let (z2, k) = (2.0 * osc.zeta, osc.k);
        let mut coef = [0.0; SERIES_TERMS];
        coef[0] = x0;
        coef[1] = v0;
        let (mut d0, mut d1) = (v0, k * (xp - x0) - z2 * v0); // x_(n-1), x_n
        for n in 2..SERIES_TERMS {
            coef[n] = d1 * INV_FACTORIAL[n];
            (d0, d1) = (d1, -z2 * d1 - k * d0);
        }
        Flight { osc, xp, x0, v0, y0: x0 - xp, coef, t_series: osc.t_series }
    }

    /// X and X' from the Taylor series.
    #[inline]
    fn series(&self, t: f64) -> Point {
        taylor_point(&self.coef, t)
    }

    pub fn start(&self) -> Point {
        Point { t: 0.0, x: self.x0, v: self.v0 }
    }

    /// The equilibrium X_p = C / k (the limit of an overdamped flight).
    pub fn equilibrium(&self) -> f64 {
        self.xp
    }

    /// X and X' at local time `t` (module docs; the series near the start).
    #[inline]
    pub fn at(&self, t: f64) -> Point {
        if t <= self.t_series {
            return self.series(t);
        }
        let (p, q) = self.osc.basis(t);
        let z = self.osc.zeta;
        Point { t, x: self.xp + self.y0 * (p + z * q) + self.v0 * q, v: self.v0 * (p - z * q) - self.osc.k * self.y0 * q }
    }

    /// X'' from the ODE.
    #[inline]
    pub fn acceleration(&self, x: f64, v: f64) -> f64 {
        self.osc.k * (self.xp - x) - 2.0 * self.osc.zeta * v
    }

    /// The integral of X over [0, e.t] from the end values (module docs).
    #[inline]
    pub fn integral(&self, e: &Point) -> f64 {
        self.xp * e.t - ((e.v - self.v0) + 2.0 * self.osc.zeta * (e.x - self.x0)) / self.osc.k
    }

    /// The first zero of X' after local time 0 (None: X' keeps its sign for ever).
    ///
    /// X' = e^(-zeta t) (V0 C - w S) with w = zeta V0 + k Y0, so: tan(wt) = w V0 / w_ (under),
    /// t = V0 / w (critical), tanh(mu t) = mu V0 / w (over).
    pub fn first_turn(&self) -> Option<f64> {
        let w = self.osc.zeta * self.v0 + self.osc.k * self.y0;
        match self.osc.damping {
            Damping::Under { omega } => {
                if self.v0 == 0.0 && w == 0.0 {
                    return None; // at rest at the equilibrium
                }
                let mut theta = if w == 0.0 { 0.5 * PI } else { (omega * self.v0 / w).atan() };
                if theta <= 0.0 {
                    theta += PI;
                }
                Some(theta / omega)
            }
            Damping::Critical => {
                let t = self.v0 / w;
                (t > 0.0 && t.is_finite()).then_some(t)
            }
            Damping::Over { mu, .. } => {
                let r = mu * self.v0 / w;
                (r > 0.0 && r < 1.0).then(|| r.atanh() / mu)
            }
        }
    }

    /// The zero of X' that follows the zero at `t` (only an underdamped flight has one: pi / w later).
    pub fn next_turn(&self, t: f64) -> Option<f64> {
        match self.osc.damping {
            Damping::Under { omega } => Some(t + PI / omega),
            _ => None,
        }
    }

    /// The crossing of X = `level` in the monotone bracket [a, b], where a is before the level
    /// and b at or past it. Safeguarded Halley iteration (bisection when a step leaves the
    /// bracket) to machine precision; the first guess solves the Taylor quadratic at a.
    /// `b.x` may be infinite when only the bracket's time is known (a crossing known to come
    /// before a turn, see `walk`).
    pub fn crossing(&self, level: f64, a: Point, b: Point) -> Point {
        if a.x == level {
            return a;
        }
        if b.x == level {
            return b;
        }
        let rising = a.x < level;
        let (mut lo, mut hi) = (a, b);
        let mut t = lo.t + first_root(0.5 * self.acceleration(a.x, a.v), a.v, a.x - level).unwrap_or(f64::NAN);
        for _ in 0..200 {
            if !(t > lo.t && t < hi.t) {
                t = 0.5 * (lo.t + hi.t);
                if !(t > lo.t && t < hi.t) {
                    break; // the bracket is two adjacent floats
                }
            }
            let p = self.at(t);
            let f = p.x - level;
            if f == 0.0 {
                return p;
            }
            if (f < 0.0) == rising {
                lo = p;
            } else {
                hi = p;
            }
            let acc = self.acceleration(p.x, p.v);
            let den = 2.0 * p.v * p.v - f * acc;
            let dt = -2.0 * f * p.v / den;
            if dt.abs() <= 4.0 * f64::EPSILON * t.abs() {
                return p;
            }
            t += dt;
        }
        if (lo.x - level).abs() <= (hi.x - level).abs() {
            lo
        } else {
            hi
        }
    }

    /// Is the crossing of `level` before the first turn certain from the start alone? Yes when
    /// the flight starts at or moving towards the equilibrium X_p and X_p lies beyond the level:
    /// a damped oscillation passes its equilibrium before it turns (between two turns Y = X - X_p
    /// changes sign once), and an overdamped one that turns at all has passed it too.
    fn crosses_before_turn(&self, level: f64) -> bool {
        let towards = self.v0 * (self.xp - self.x0) >= 0.0;
        towards && ((self.x0 > level && self.xp < level) || (self.x0 < level && self.xp > level))
    }

    /// The crossing of X = `level` after `a` on an interval that runs monotonically to the
    /// equilibrium X_p beyond the level (no turn left), if it comes before local time `t_max`.
    pub fn crossing_before(&self, level: f64, a: Point, t_max: f64) -> Option<Point> {
        let past = |x: f64| if self.xp < level { x <= level } else { x >= level };
        let mut h = first_root(0.5 * self.acceleration(a.x, a.v), a.v, a.x - level).unwrap_or(1.0).max(1e-3);
        loop {
            let tb = (a.t + h).min(t_max);
            let b = self.at(tb);
            if past(b.x) {
                return Some(self.crossing(level, a, b));
            }
            if tb >= t_max {
                return None;
            }
            h *= 2.0;
        }
    }
}

/// The smallest positive root of alpha h^2 + beta h + gamma = 0 (stable form).
pub(super) fn first_root(alpha: f64, beta: f64, gamma: f64) -> Option<f64> {
    let disc = beta * beta - 4.0 * alpha * gamma;
    if !(disc >= 0.0) {
        return None;
    }
    let q = -0.5 * (beta + beta.signum() * disc.sqrt());
    let r1 = q / alpha;
    let r2 = gamma / q;
    [r1, r2].into_iter().filter(|r| *r > 0.0 && r.is_finite()).reduce(f64::min)
}


/// The first watched crossing of a stop in the monotone bracket [a, b] (b a turn of X, or any
/// point before the next turn).
pub(super) fn stop_crossing<F: FlightPath>(fl: &F, slots: &FlightSlots, a: Point, b: Point) -> Option<(usize, Point)> {
    if let Some(k) = slots.seat {
        if a.x > 0.0 && b.x <= 0.0 {
            return Some((k, fl.crossing(0.0, a, b)));
        }
    }
    if let Some(k) = slots.lift_stop {
        if a.x < 1.0 && b.x >= 1.0 {
            return Some((k, fl.crossing(1.0, a, b)));
        }
    }
    None
}

/// Walk a flight's monotone intervals from its start until the first watched event within local
/// time `span`: its slot, with `pts` holding the interval ends passed (start, turns, the event).
/// None: no event within `span`.
pub(super) fn walk(fl: &Flight, slots: &FlightSlots, span: f64, pts: &mut Vec<Point>) -> Option<usize> {
    pts.clear();
    let mut a = fl.start();
    pts.push(a);
    let mut turn = fl.first_turn();
    loop {
        match turn {
            Some(tz) => {
                if pts.len() == 1 {
                    // The stop ahead, when its crossing before the first turn is certain: no need
                    // to evaluate the turn.
                    let ahead = if fl.equilibrium() < 0.0 { slots.seat.map(|k| (k, 0.0)) } else if fl.equilibrium() > 1.0 { slots.lift_stop.map(|k| (k, 1.0)) } else { None };
                    if let Some((k, level)) = ahead {
                        if fl.crosses_before_turn(level) {
                            let far = if level == 0.0 { f64::NEG_INFINITY } else { f64::INFINITY };
                            let e = fl.crossing(level, a, Point { t: tz, x: far, v: 0.0 });
                            if e.t > span {
                                return None;
                            }
                            pts.push(e);
                            return Some(k);
                        }
                    }
                }
                let b = fl.at(tz);
                if let Some((k, e)) = stop_crossing(fl, slots, a, b) {
                    if e.t > span {
                        return None;
                    }
                    pts.push(e);
                    return Some(k);
                }
                if tz > span {
                    return None;
                }
                pts.push(b);
                if let Some(k) = slots.velocity_zero {
                    return Some(k);
                }
                a = b;
                turn = fl.next_turn(tz);
            }
            None => {
                // Monotone for ever, towards X_p: a stop beyond X_p is reached at a finite time.
                let xp = fl.equilibrium();
                let hit = match (slots.seat, slots.lift_stop) {
                    (Some(k), _) if a.x > 0.0 && xp < 0.0 => fl.crossing_before(0.0, a, span).map(|e| (k, e)),
                    (_, Some(k)) if a.x < 1.0 && xp > 1.0 => fl.crossing_before(1.0, a, span).map(|e| (k, e)),
                    _ => None,
                };
                let (k, e) = hit?;
                pts.push(e);
                return Some(k);
            }
        }
    }
}

/// Report the piece [a, b] (one area law) to an observer in sub-steps of at most
/// [`TRACE_STEP`], with the closed form as interpolant. `q_a`, `q_b` (>= q_a) are the flow state

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form against the ODE: X'' + 2 zeta X' + k X = C at random times (finite
    /// differences of the closed form's own X'), all three damping cases.
    #[test]
    fn flight_solves_the_ode_in_every_damping_case() {
        for &(zeta, k) in &[(0.05, 1.0), (0.0, 1.0), (1.0, 1.0), (3.0, 1.0), (0.5, 0.2), (20.0, 0.9)] {
            let osc = Oscillator::new(zeta, k);
            let fl = Flight::new(osc, -12.0, 0.3, 2.0);
            let s = fl.start();
            assert_eq!((s.x, s.v), (0.3, 2.0));
            let p0 = fl.at(0.0);
            assert!((p0.x - 0.3).abs() < 1e-14 && (p0.v - 2.0).abs() < 1e-14, "{zeta} {k}: {p0:?}");
            for &t in &[0.01, 0.3, 1.7, 4.0] {
                let h = 1e-5;
                let (m, p, c) = (fl.at(t - h), fl.at(t + h), fl.at(t));
                let dx = (p.x - m.x) / (2.0 * h);
                let dv = (p.v - m.v) / (2.0 * h);
                assert!((dx - c.v).abs() < 1e-7 * (1.0 + c.v.abs()), "{zeta} {k} {t}: X' {dx} vs {}", c.v);
                let resid = dv + 2.0 * zeta * c.v + k * c.x + 12.0;
                assert!(resid.abs() < 1e-6 * (1.0 + dv.abs()), "{zeta} {k} {t}: residual {resid}");
                // The integral against Simpson's rule.
                let n = 20_000;
                let hh = t / n as f64;
                let mut sum = fl.at(0.0).x + c.x;
                for j in 1..n {
                    sum += fl.at(j as f64 * hh).x * if j % 2 == 1 { 4.0 } else { 2.0 };
                }
                let simpson = sum * hh / 3.0;
                let got = fl.integral(&c);
                assert!((got - simpson).abs() < 1e-10 * (1.0 + simpson.abs()), "{zeta} {k} {t}: {got} vs {simpson}");
            }
        }
    }

    #[test]
    fn turns_are_the_zeros_of_the_velocity() {
        for &(zeta, k, v0) in &[(0.05, 1.0, 3.0), (0.05, 1.0, -3.0), (0.05, 1.0, 0.0), (2.0, 1.0, 5.0), (1.0, 1.0, 5.0)] {
            let fl = Flight::new(Oscillator::new(zeta, k), -12.0, 0.5, v0);
            match fl.first_turn() {
                Some(tz) => {
                    assert!(tz > 0.0);
                    assert!(fl.at(tz).v.abs() < 1e-13, "{zeta} {k} {v0}: {:?}", fl.at(tz));
                    // X' keeps its sign before the turn.
                    for j in 1..100 {
                        let v = fl.at(tz * j as f64 / 100.0).v;
                        assert!(v * if v0 != 0.0 { v0 } else { -1.0 } > 0.0, "{zeta} {k} {v0}");
                    }
                }
                None => assert!(zeta * zeta >= k && v0 <= 0.0, "{zeta} {k} {v0}: no turn"),
            }
        }
        // Undamped from rest: X = X_p + Y0 cos t, turns at pi, 2 pi.
        let fl = Flight::new(Oscillator::new(0.0, 1.0), -12.0, 1.0, 0.0);
        let t1 = fl.first_turn().unwrap();
        assert!((t1 - PI).abs() < 1e-15);
        assert!((fl.next_turn(t1).unwrap() - 2.0 * PI).abs() < 1e-14);
    }

    /// A single flight from rest, undamped and without friction: X = X_p + (1 - X_p) cos t
    /// reaches the seat at cos T = -X_p / (1 - X_p) with speed (1 - X_p) sin T, and
    /// integral X = X_p T + (1 - X_p) sin T.
    #[test]
    fn a_single_flight_from_rest_is_exact() {
        let xp: f64 = -12.075;
        let fl = Flight::new(Oscillator::new(0.0, 1.0), xp, 1.0, 0.0);
        let slots = FlightSlots { seat: Some(0), lift_stop: Some(1), velocity_zero: None };
        let mut pts = Vec::new();
        assert_eq!(walk(&fl, &slots, 100.0, &mut pts), Some(0));
        let e = pts[pts.len() - 1];
        let tt = (-xp / (1.0 - xp)).acos();
        assert!((e.t - tt).abs() < 4.0 * f64::EPSILON * tt, "{} vs {tt}", e.t);
        assert!(e.x.abs() < 1e-14);
        assert!((e.v + (1.0 - xp) * tt.sin()).abs() < 1e-13, "{} vs {}", e.v, -(1.0 - xp) * tt.sin());
        let exact = xp * tt + (1.0 - xp) * tt.sin();
        assert!((fl.integral(&e) - exact).abs() < 1e-14, "{} vs {exact}", fl.integral(&e));
    }

    /// Grazing: an undamped flight from the seat with V0 = sqrt(1 - 2 X_p) has its apex exactly
    /// at the lift stop. A hair below it turns without touching; a hair above it hits at the
    /// apex's time with a speed of order sqrt(2 |a| excess).
    #[test]
    fn a_flight_that_grazes_the_lift_stop() {
        let xp: f64 = -12.075;
        let slots = FlightSlots { seat: Some(0), lift_stop: Some(1), velocity_zero: None };
        let v_graze = (1.0 - 2.0 * xp).sqrt();
        let mut pts = Vec::new();
        for (dv, hits) in [(-1e-9, false), (1e-9, true)] {
            let fl = Flight::new(Oscillator::new(0.0, 1.0), xp, 0.0, v_graze + dv);
            let k = walk(&fl, &slots, 100.0, &mut pts).unwrap();
            let e = pts[pts.len() - 1];
            let apex = fl.first_turn().unwrap();
            if hits {
                assert_eq!(k, 1);
                assert!((e.x - 1.0).abs() < 1e-15 && e.v > 0.0);
                // apex = X_p + sqrt(X_p^2 + V0^2), so apex - 1 = V0 dv / (1 - X_p) to first order,
                // and the speed at X = 1 is sqrt(2 |X''| (apex - 1)) with |X''| = 1 - X_p there.
                let speed = (2.0 * v_graze * dv).sqrt();
                assert!((e.v - speed).abs() < 1e-2 * speed, "{} vs {speed}", e.v);
                assert!((apex - e.t) > 0.0 && (apex - e.t) < 1e-4);
            } else {
                // It passes its apex below 1 and comes back to the seat.
                assert_eq!(k, 0);
                assert!(pts.len() == 3 && pts[1].x < 1.0 && pts[1].x > 1.0 - 1e-8, "{pts:?}");
                assert!(e.x.abs() < 1e-14 && e.v < 0.0);
            }
        }
        // A damped oscillation around X_p = 0.4 whose second extremum (a minimum) grazes the seat
        // after its first (a maximum) stayed below the lift stop: found in the second interval.
        let osc = Oscillator::new(0.05, 1.0);
        // From X0 = X_p with V0 the turns do not depend on V0 and the extremum's distance from
        // X_p is linear in V0.
        let probe = Flight::new(osc, 0.4, 0.4, 1.0);
        let t1 = probe.first_turn().unwrap();
        let t2 = probe.next_turn(t1).unwrap();
        let depth = 0.4 - probe.at(t2).x;
        // Scale V0 so that the minimum sits at -/+ 1e-12.
        for (excess, hits) in [(1e-12, true), (-1e-12, false)] {
            let v0 = (0.4 + excess) / depth;
            let fl = Flight::new(osc, 0.4, 0.4, v0);
            let max1 = fl.at(t1).x;
            assert!(max1 < 1.0, "first extremum {max1}");
            let got = walk(&fl, &slots, 30.0, &mut pts);
            if hits {
                assert_eq!(got, Some(0));
                let e = pts[pts.len() - 1];
                assert!(e.t > t1 && e.t <= t2 + 1e-9 && e.x.abs() < 1e-14, "{e:?}");
            } else {
                // Never reaches a stop (it decays towards 0.5): no event within the span.
                assert_eq!(got, None, "{pts:?}");
            }
        }
    }
}

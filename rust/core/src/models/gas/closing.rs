//! The closing phase in closed form (paper 001, eq. 10 after the pulse; docs/models/gas.md,
//! "Equations").
//!
//! After the pulse end the coil current is zero at once (paper section 1, "instantaneous drop"),
//! so in free flight the needle obeys a linear ODE with constant coefficients: eq. 10 with I = 0
//! on the "-" branch, `gap_dependent_force` included (`ClosingLaw` in [`super::model`]):
//!
//! ```text
//! X'' + 2 zeta X' + k X = C_s,    k = 1 - (g1-)^2 g,    C_s = (g1-)^2 - g3 P + g5 - g4 s
//! ```
//!
//! (s = +1 / -1 the direction of motion, a discrete mode; g the gap gain, 0 when off). With
//! X_p = C_s / k, Y0 = X0 - X_p, lambda = zeta^2 - k and the basis p = e^(-zeta t) C(t),
//! q = e^(-zeta t) S(t), where (C, S) = (cos wt, sin(wt) / w) with w^2 = -lambda (underdamped),
//! (1, t) (critical), (cosh mu t, sinh(mu t) / mu) with mu^2 = lambda (overdamped):
//!
//! ```text
//! X(t)  = X_p + Y0 (p + zeta q) + V0 q
//! X'(t) = V0 (p - zeta q) - k Y0 q                                   (q' = p - zeta q, p' = lambda q - zeta p)
//! integral_0^t X = X_p t - (X'(t) - V0 + 2 zeta (X(t) - X0)) / k     (the ODE integrated once)
//! ```
//!
//! The flow integrand of eq. 16 is X, or min(1, X / (1 - s)) with `lift_saturated_flow`; the
//! flight stays in [0, 1], so the integral of each piece follows from the line above.
//!
//! Events. The zeros of X' are closed-form (tan(wt) = w V0 / (zeta V0 + k Y0), or the tanh /
//! linear analogue), and between two consecutive zeros X is monotone: each level (the seat
//! X = 0, the lift stop X = 1, the saturation lift 1 - s) is crossed at most once there, and the
//! values at the interval ends decide whether it is. That handles grazing exactly: a damped
//! sinusoid whose extremum touches a stop reaches it if and only if the extremum is at or beyond
//! it, and no crossing can hide between two samples. The crossing itself is located inside its
//! monotone bracket by safeguarded Halley iteration on the analytic X (X' and X'' are exact), to
//! machine precision.
//!
//! Rules. Every event is applied by the model's own `apply_event` (the same code as on the
//! numerical path): impact restitution X'+ = -sqrt(xi) X'- per stop (eq. 12, `xi_seat_delta` at
//! the seat), rest when the rebound is slower than `REST_SPEED` (or its flight shorter than 100
//! event resolutions; the closed form is exact, so the fixed-step rule of explicit Euler does not
//! apply here), Karnopp stick at X' = 0 while |F| <= g4, resting on the lift stop while
//! F >= -g4 (docs/models/gas.md, "Equations"), and the run ends when the needle rests on the
//! seat. The time resolution and the Zeno guard are the driver's ([`EventClock`]). A needle that
//! rests on the lift stop or sticks never moves again (the forces are constant): that is the
//! closing-horizon error, as on the numerical path.
//!
//! Where it does not apply (see `GasInjector::closing_law`): `eddy_current_lag` and
//! `current_decay` add exponentially decaying forcing (and, with the gap gain, a time-varying
//! stiffness); the flights would still have closed forms, but the velocity zeros would not, and
//! with them goes the exact isolation of the events above (the lagged force can also lift the
//! needle off the seat again). `rail_pressure_drop` couples the flow back into the force, and user
//! terms are arbitrary. Those closing phases are integrated.
//!
//! Output. An observer that wants steps (a trajectory recorder) gets each monotone piece of a
//! flight in sub-steps of at most [`TRACE_STEP`], with the closed form as the interpolant, so
//! dense samples inside the closing phase are exact. Reported lifts are clipped to [0, 1] and
//! the reported mass is kept non-decreasing: the closed form's rounding is ~1 ulp of |X_p|.

use super::model::{idx, ClosingLaw, FlightSlots, GasInjector};
use crate::error::SolveError;
use crate::hybrid::contact::{Motion, Stop};
use crate::hybrid::system::{EventCtx, Observer, State, System};
use crate::solver::{integrate, EventClock, Method, Options, Solution, Stats};
use std::f64::consts::PI;

/// Smallest stiffness k = 1 - (g1-)^2 g handled in closed form. Below it (a remanent force that
/// nearly cancels the spring, or overcomes it) X_p = C / k grows and the closed form's rounding
/// with it; the closing phase is then integrated numerically.
pub const K_MIN: f64 = 1e-2;

/// Longest sub-step (theta units) of a flight handed to an observer that records steps (0.02 theta =
/// 29 us: a smooth trace of the closing bounces).
pub const TRACE_STEP: f64 = 0.02;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Damping {
    /// lambda < 0: w = sqrt(-lambda)
    Under { omega: f64 },
    /// lambda = 0
    Critical,
    /// lambda > 0: mu = sqrt(lambda); the exponents -zeta + mu (computed as -k / (zeta + mu))
    /// and -zeta - mu
    Over { mu: f64, slow: f64, fast: f64 },
}

/// The homogeneous part of X'' + 2 zeta X' + k X = C (k > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator {
    zeta: f64,
    k: f64,
    damping: Damping,
    /// Where a flight's Taylor series holds: SERIES_REACH / R, R the largest |root|.
    t_series: f64,
}

impl Oscillator {
    pub fn new(zeta: f64, k: f64) -> Self {
        let lambda = zeta * zeta - k;
        let damping = if lambda < 0.0 {
            Damping::Under { omega: (-lambda).sqrt() }
        } else if lambda == 0.0 {
            Damping::Critical
        } else {
            let mu = lambda.sqrt();
            Damping::Over { mu, slow: -k / (zeta + mu), fast: -zeta - mu }
        };
        let reach = match damping {
            Damping::Under { .. } | Damping::Critical => k.sqrt(),
            Damping::Over { fast, .. } => -fast,
        };
        Oscillator { zeta, k, damping, t_series: SERIES_REACH / reach }
    }

    /// (p, q) = e^(-zeta t) (C(t), S(t)) (module docs).
    #[inline]
    fn basis(&self, t: f64) -> (f64, f64) {
        match self.damping {
            Damping::Under { omega } => {
                let e = (-self.zeta * t).exp();
                let (s, c) = (omega * t).sin_cos();
                (e * c, e * s / omega)
            }
            Damping::Critical => {
                let e = (-self.zeta * t).exp();
                (e, e * t)
            }
            Damping::Over { mu, slow, fast } => {
                if mu * t < 1.0 {
                    let e = (-self.zeta * t).exp();
                    (e * (mu * t).cosh(), e * (mu * t).sinh() / mu)
                } else {
                    // e^(-zeta t) cosh / sinh(mu t) as two exponentials (no overflow).
                    let (a, b) = ((slow * t).exp(), (fast * t).exp());
                    (0.5 * (a + b), 0.5 * (a - b) / mu)
                }
            }
        }
    }
}

/// A point of a flight: local time (from the flight's start), lift, velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub t: f64,
    pub x: f64,
    pub v: f64,
}

/// Terms of the Taylor series of a flight (degree 14).
const SERIES_TERMS: usize = 15;
/// The series is used for R t <= this, R = the largest |root| of r^2 + 2 zeta r + k: the
/// coefficients grow like R^n / n!, so the first term left out is below 0.3^15 / 15! = 1e-20 of
/// the flight's scale (|Y0| + |V0| / R).
const SERIES_REACH: f64 = 0.3;

/// 1 / n! for the series.
const INV_FACTORIAL: [f64; SERIES_TERMS] = {
    let mut t = [1.0; SERIES_TERMS];
    let mut n = 1;
    while n < SERIES_TERMS {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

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

    /// X and X' from the Taylor series (Horner).
    #[inline]
    fn series(&self, t: f64) -> Point {
        let c = &self.coef;
        let mut x = c[SERIES_TERMS - 1];
        let mut v = (SERIES_TERMS - 1) as f64 * c[SERIES_TERMS - 1];
        // (Plain multiply-adds: `mul_add` is a library call without the FMA target feature.)
        for n in (1..SERIES_TERMS - 1).rev() {
            x = x * t + c[n];
            v = v * t + n as f64 * c[n];
        }
        Point { t, x: x * t + c[0], v }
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
fn first_root(alpha: f64, beta: f64, gamma: f64) -> Option<f64> {
    let disc = beta * beta - 4.0 * alpha * gamma;
    if !(disc >= 0.0) {
        return None;
    }
    let q = -0.5 * (beta + beta.signum() * disc.sqrt());
    let r1 = q / alpha;
    let r2 = gamma / q;
    [r1, r2].into_iter().filter(|r| *r > 0.0 && r.is_finite()).reduce(f64::min)
}

/// The flow-area law on one piece of a flight (eq. 16).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Area {
    /// a = gain X
    Lift(f64),
    /// a = 1 (`lift_saturated_flow` above 1 - s)
    Full,
}

impl Area {
    /// The area integral from `a` to `b` on this law.
    #[inline]
    fn integral(self, fl: &Flight, a: &Point, b: &Point) -> f64 {
        match self {
            Area::Lift(g) => g * (fl.integral(b) - fl.integral(a)),
            Area::Full => b.t - a.t,
        }
    }
}

/// Split a flight's monotone intervals (consecutive `pts`) into pieces of one area law: at the
/// crossing of X = 1 - s with `lift_saturated_flow` (at most one per monotone interval).
fn for_each_piece(fl: &Flight, pts: &[Point], law: &ClosingLaw, mut f: impl FnMut(Point, Point, Area)) {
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

/// The first watched crossing of a stop in the monotone bracket [a, b] (b a turn of X).
fn stop_crossing(fl: &Flight, slots: &FlightSlots, a: Point, b: Point) -> Option<(usize, Point)> {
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
fn walk(fl: &Flight, slots: &FlightSlots, span: f64, pts: &mut Vec<Point>) -> Option<usize> {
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
/// at a and b. Reported lifts are clipped to [0, 1] and reported flow states kept within
/// [q_a, q_b] and non-decreasing from one sub-step end to the next (rounding, see module docs).
#[allow(clippy::too_many_arguments)]
fn report<O: Observer<6>>(obs: &mut O, fl: &Flight, t_flight: f64, y: &State<6>, a: Point, b: Point, area: Area, q_a: f64, q_b: f64) {
    let n = ((b.t - a.t) / TRACE_STEP).ceil().max(1.0) as usize;
    let state = |tau: f64, q_lo: f64, q_hi: f64| -> State<6> {
        let tau = tau.max(a.t).min(b.t);
        let p = if tau == b.t { b } else { fl.at(tau) };
        let mut s = *y;
        s[idx::LIFT] = p.x.max(0.0).min(1.0);
        s[idx::VELOCITY] = p.v;
        s[idx::FLOW_INTEGRAL] = (q_a + area.integral(fl, &a, &p)).max(q_lo).min(q_hi);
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

/// The closing phase of `sys` from the pulse end at `t` (its reset already applied) to the rest
/// on the seat, in closed form. None when the closed form does not apply (see
/// [`GasInjector::closing_law`]): the caller integrates numerically. `t_end` is the closing
/// horizon; `method` integrates the remainder numerically in the one case the closed form does
/// not model (a flight that starts at rest against its own direction: the mode machine never
/// produces it after the pulse).
pub(super) fn close<O: Observer<6>>(
    sys: &mut GasInjector,
    t: f64,
    y: &State<6>,
    t_end: f64,
    method: Method,
    opts: &Options,
    obs: &mut O,
) -> Option<Result<Solution<6>, SolveError>> {
    let law = sys.closing_law()?;
    Some(run(sys, &law, t, *y, t_end, method, opts, obs))
}

#[allow(clippy::too_many_arguments)]
fn run<O: Observer<6>>(
    sys: &mut GasInjector,
    law: &ClosingLaw,
    t0: f64,
    y0: State<6>,
    t_end: f64,
    method: Method,
    opts: &Options,
    obs: &mut O,
) -> Result<Solution<6>, SolveError> {
    let osc = Oscillator::new(law.zeta, law.k);
    let mut clock = EventClock::new(opts, t0, t_end);
    let mut stats = Stats::default();
    let (mut t, mut y) = (t0, y0);
    let mut pts: Vec<Point> = Vec::with_capacity(8);
    let wants_steps = obs.wants_steps();
    loop {
        let s = match sys.motion() {
            Motion::Free(s) => s as f64,
            Motion::Resting(Stop::Lower) => {
                stats.n_events = clock.n_events();
                return Ok(Solution { t, y, stopped_by_event: true, stats });
            }
            // Resting on the lift stop or stuck: the forces are constant after the pulse, so
            // the needle never moves again (the closing horizon runs out).
            _ => {
                stats.n_events = clock.n_events();
                return Ok(Solution { t: t_end, y, stopped_by_event: false, stats });
            }
        };
        let fl = Flight::new(osc, law.c0 - law.g4 * s, y[idx::LIFT], y[idx::VELOCITY]);
        if y[idx::VELOCITY] == 0.0 {
            let a = fl.acceleration(y[idx::LIFT], 0.0);
            if s * a < 0.0 {
                // Not a state the mode machine leaves after the pulse (Karnopp would hold it):
                // integrate the rest numerically, with the same rules.
                let mut sol = integrate(sys, t, y, t_end, method, opts, obs)?;
                sol.stats.n_events += clock.n_events();
                sol.stats.n_steps += stats.n_steps;
                sol.stats.n_accepted += stats.n_accepted;
                return Ok(sol);
            }
        }
        let slots = sys.flight_slots();
        let Some(k) = walk(&fl, &slots, t_end - t, &mut pts) else {
            stats.n_events = clock.n_events();
            return Ok(Solution { t: t_end, y, stopped_by_event: false, stats });
        };
        // The flow over the flight, piece by piece.
        let mut q = y[idx::FLOW_INTEGRAL];
        for_each_piece(&fl, &pts, law, |a, b, area| {
            // The true integrand is >= 0; a piece near a stop may come out -1e-16 by rounding.
            let q_b = q + area.integral(&fl, &a, &b).max(0.0);
            if wants_steps {
                report(obs, &fl, t, &y, a, b, area, q, q_b);
            }
            q = q_b;
        });
        let e = pts[pts.len() - 1];
        let t_ev = t + e.t;
        y[idx::LIFT] = e.x.clamp(0.0, 1.0);
        y[idx::VELOCITY] = e.v;
        y[idx::FLOW_INTEGRAL] = q;
        stats.n_steps += 1;
        stats.n_accepted += 1;
        clock.count(t_ev)?;
        let ctx = EventCtx { fixed_step: None, time_resolution: clock.time_resolution(t_ev) };
        let before = y;
        let out = sys.apply_event(k, t_ev, &mut y, &ctx);
        obs.event(t_ev, out.label, &before, &y);
        t = t_ev;
        if out.stop {
            stats.n_events = clock.n_events();
            return Ok(Solution { t, y, stopped_by_event: true, stats });
        }
    }
}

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

    /// The flow of a saturated flight (split at X = 1 - s) against Simpson's rule on
    /// min(1, X / (1 - s)) of the same closed form, over a drop from the lift stop to the seat.
    #[test]
    fn saturated_flow_of_a_flight_is_its_clipped_integral() {
        let sat = 0.3;
        let law = ClosingLaw { zeta: 0.05, k: 1.0, c0: -12.075, g4: 1.7, saturation: Some(1.0 - sat), area_gain: 1.0 / (1.0 - sat) };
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

    /// A bounce cascade's accumulation, exactly: undamped (zeta = 0) and frictionless (g4 = 0),
    /// after a 6 ms pulse the needle rests on the lift stop; it drops as X = X_p + (1 - X_p) cos t
    /// to the seat (speed v1 = (1 - X_p) sin T0 at cos T0 = -X_p / (1 - X_p)), and every rebound at
    /// speed v flies X = X_p (1 - cos t) + v sin t for T = 2 atan(v / |X_p|) and comes back at the
    /// same speed (energy is conserved), with integral X_p (T - sin T) + v (1 - cos T). The
    /// cascade rebounds at e v_n while that is above `REST_SPEED`, then rests.
    #[test]
    fn a_bounce_cascade_accumulates_exactly() {
        use super::super::chart::{simulate, Closing, RunConfig};
        use super::super::effects::GasEffects;
        use super::super::model::REST_SPEED;
        use super::super::params::DimensionlessParams;
        let d = DimensionlessParams { zeta: 0.0, g4: 0.0, ..DimensionlessParams::paper() };
        let p = 9e5;
        let m = GasInjector::new(&d, &GasEffects::none(), p).unwrap();
        let cfg = RunConfig { closing: Closing::Analytic, ..RunConfig::default() };
        let inj = simulate(&m, 6.0, &[], &cfg).unwrap();
        let k0 = inj.events.iter().position(|e| e.label == "pulse_end").unwrap();
        let pe = &inj.events[k0];
        assert_eq!((pe.lift_after, pe.velocity_after_m_s), (1.0, 0.0), "resting on the lift stop at the pulse end");
        let j = inj.trajectory.t_s.iter().position(|&t| t == pe.t_s).unwrap();
        let q_open_mg = inj.trajectory.mass_mg[j];

        let xp = -d.g3 * p / d.conditions.ambient_pressure + d.g5; // c0 / k with g1- = 0
        let t0 = (-xp / (1.0 - xp)).acos();
        let mut total = xp * t0 + (1.0 - xp) * t0.sin();
        let e = d.xi.sqrt();
        let mut v = (1.0 - xp) * t0.sin();
        let mut impacts = 0;
        while e * v > REST_SPEED {
            v *= e;
            let tt = 2.0 * (v / -xp).atan();
            total += xp * (tt - tt.sin()) + v * (1.0 - tt.cos());
            impacts += 1;
        }
        let expected = q_open_mg + d.mass_scale(p) * 1e6 * total;
        let closing: Vec<&str> = inj.events[k0 + 1..].iter().map(|e| e.label).collect();
        assert_eq!(closing.iter().filter(|l| **l == "impact_seat").count(), impacts);
        assert_eq!(closing.last(), Some(&"rest_seat"));
        assert!((inj.mass_mg - expected).abs() < 1e-12 * expected, "{} vs {expected}", inj.mass_mg);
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

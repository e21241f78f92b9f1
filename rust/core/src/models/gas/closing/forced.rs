//! A flight under a decaying coil force: the closed-form solution of
//!
//! ```text
//! X'' + 2 zeta X' + k X = c + sum_j a_j e^(-r_j t)
//! ```
//!
//! (paper 001, eq. 10 after the pulse with the coil force of `eddy_current_lag` or
//! `current_decay`, [`super::drive`]), its Taylor series near the start, its flow integral, and
//! the walk over its monotone intervals to the first event, with every turn of X isolated by the
//! chain of [`super::expsum`].
//!
//! With X_p = c / k, the particular amplitudes P_j = a_j / D(r_j), D(r) = r^2 - 2 zeta r + k (the
//! characteristic polynomial at -r), and the homogeneous part from Y0 = X0 - X_p - sum P_j,
//! W0 = V0 + sum r_j P_j in the basis (p, q) of [`Oscillator`]:
//!
//! ```text
//! X(t)  = X_p + sum_j P_j e^(-r_j t) + Y0 (p + zeta q) + W0 q
//! X'(t) = -sum_j r_j P_j e^(-r_j t) + W0 (p - zeta q) - k Y0 q
//! integral_0^t X = (c t + sum_j a_j (1 - e^(-r_j t)) / r_j - (X'(t) - V0) - 2 zeta (X(t) - X0)) / k
//! ```
//!
//! (the last line is the ODE integrated once). A forcing rate at a root of D (a decay rate of the
//! needle itself, only overdamped or near-critical needles have real ones) makes P_j large and
//! the sum lose digits: [`ForcedFlight::new`] refuses rates with |D(r)| < [`RESONANCE_GAP`]
//! (r^2 + k), and the closing phase is integrated numerically there.

use super::super::model::FlightSlots;
use super::expsum::{Chain, ExpSum, Sample, MAX_RATES};
use super::flight::{first_root, stop_crossing, taylor_point, FlightPath, Point};
use super::oscillator::{Hom, Oscillator, INV_FACTORIAL, SERIES_REACH, SERIES_TERMS};

/// The smallest |D(r)| / (r^2 + k) of a forcing rate handled in closed form (see the module
/// docs): the particular amplitudes stay below 100 |a| / (r^2 + k), so the closed form's rounding
/// stays below ~1e-13 of the forcing's scale.
pub(super) const RESONANCE_GAP: f64 = 1e-2;

/// Is the forcing rate r within [`RESONANCE_GAP`] of a root of D (module docs)?
pub(super) fn resonates(osc: &Oscillator, r: f64) -> bool {
    let d = r * r - 2.0 * osc.zeta * r + osc.k;
    !(d.abs() >= RESONANCE_GAP * (r * r + osc.k))
}

/// The forcing c + sum_j a_j e^(-r_j t) of a flight (at most three rates).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Forcing {
    pub c: f64,
    pub n: usize,
    pub a: [f64; MAX_RATES],
    pub r: [f64; MAX_RATES],
}

/// One flight under a decaying forcing with L - 1 rates (module docs); the velocity's chain has
/// L levels.
#[derive(Clone, Copy, Debug)]
pub(super) struct ForcedFlight<const L: usize> {
    osc: Oscillator,
    /// The forcing: c + sum_(j < L-1) a_j e^(-r_j t).
    c: f64,
    a: [f64; L],
    r: [f64; L],
    x0: f64,
    v0: f64,
    xp: f64,
    /// The particular amplitudes P_j.
    p: [f64; L],
    y0: f64,
    w0: f64,
    /// The chain of X' (its levels bracket every turn).
    chain: Chain<L>,
    /// Taylor coefficients x_n / n! (x_(n+2) = -2 zeta x_(n+1) - k x_n + f^(n)(0)).
    coef: [f64; SERIES_TERMS],
    /// The series holds on [0, t_series] (SERIES_REACH over the fastest rate, the needle's or
    /// the forcing's).
    t_series: f64,
    /// The closed form's rounding in X: a few ulps of its largest term.
    noise: f64,
}

impl<const L: usize> ForcedFlight<L> {
    /// The flight from (X0, V0) at local time 0 under `f` (with L - 1 rates); None when a
    /// forcing rate is too close to a root of D (module docs).
    pub fn new(osc: Oscillator, f: &Forcing, x0: f64, v0: f64) -> Option<Self> {
        debug_assert_eq!(f.n + 1, L);
        let (zeta, k) = (osc.zeta, osc.k);
        let xp = f.c / k;
        let (mut a, mut r, mut p) = ([0.0; L], [0.0; L], [0.0; L]);
        let (mut sum_p, mut sum_rp) = (0.0, 0.0);
        let mut reach = osc.reach();
        for j in 0..L - 1 {
            (a[j], r[j]) = (f.a[j], f.r[j]);
            if resonates(&osc, r[j]) {
                return None;
            }
            p[j] = a[j] / (r[j] * r[j] - 2.0 * zeta * r[j] + k);
            sum_p += p[j];
            sum_rp += r[j] * p[j];
            reach = reach.max(r[j]);
        }
        let y0 = x0 - xp - sum_p;
        let w0 = v0 + sum_rp;
        // X' = W0 p + (-zeta W0 - k Y0) q - sum_j r_j P_j e^(-r_j t).
        let mut vel = ExpSum { hom: Hom { alpha: w0, beta: -zeta * w0 - k * y0 }, n: L - 1, ..ExpSum::default() };
        for j in 0..L - 1 {
            (vel.c[j], vel.r[j]) = (-r[j] * p[j], r[j]);
        }
        let chain = Chain::new(osc, &vel);
        // The series: x_0 = X0, x_1 = V0, x_(n+2) = -2 zeta x_(n+1) - k x_n + f^(n)(0).
        let mut coef = [0.0; SERIES_TERMS];
        coef[0] = x0;
        coef[1] = v0;
        let (mut d0, mut d1) = (x0, v0);
        let mut fd = a; // a_j (-r_j)^n
        for n in 0..SERIES_TERMS - 2 {
            let mut forcing = if n == 0 { f.c } else { 0.0 };
            for j in 0..L - 1 {
                forcing += fd[j];
                fd[j] *= -r[j];
            }
            let d2 = forcing - k * d0 - 2.0 * zeta * d1;
            coef[n + 2] = d2 * INV_FACTORIAL[n + 2];
            (d0, d1) = (d1, d2);
        }
        let terms = xp.abs() + p.iter().map(|p| p.abs()).sum::<f64>() + y0.abs() * (1.0 + zeta) + w0.abs() / osc.reach();
        let noise = 4.0 * f64::EPSILON * terms;
        Some(ForcedFlight { osc, c: f.c, a, r, x0, v0, xp, p, y0, w0, chain, coef, t_series: SERIES_REACH / reach, noise })
    }

    pub fn start(&self) -> Point {
        Point { t: 0.0, x: self.x0, v: self.v0 }
    }

    /// X'' at the start (the ODE at local time 0).
    pub fn start_acceleration(&self) -> f64 {
        2.0 * self.coef[2]
    }

    /// The forcing at local time t from the exponentials e^(-r_j t).
    #[inline]
    fn forcing(&self, e: &[f64; L]) -> f64 {
        let mut f = self.c;
        for j in 0..L - 1 {
            f += self.a[j] * e[j];
        }
        f
    }

    /// X and X' from the Taylor series.
    #[inline]
    fn series(&self, t: f64) -> Point {
        taylor_point(&self.coef, t)
    }

    /// X'' from the Taylor series.
    #[inline]
    fn series_acceleration(&self, t: f64) -> f64 {
        let c = &self.coef;
        let mut a = ((SERIES_TERMS - 1) * (SERIES_TERMS - 2)) as f64 * c[SERIES_TERMS - 1];
        for n in (2..SERIES_TERMS - 1).rev() {
            a = a * t + (n * (n - 1)) as f64 * c[n];
        }
        a
    }

    /// X and X' in closed form from the basis and the exponentials at t.
    #[inline]
    fn closed(&self, t: f64, (p, q): (f64, f64), e: &[f64; L]) -> Point {
        let (z, k) = (self.osc.zeta, self.osc.k);
        let (mut x, mut v) = (self.xp, 0.0);
        for j in 0..L - 1 {
            x += self.p[j] * e[j];
            v -= self.r[j] * self.p[j] * e[j];
        }
        Point { t, x: x + self.y0 * (p + z * q) + self.w0 * q, v: v + self.w0 * (p - z * q) - k * self.y0 * q }
    }

    /// X, X' and X'' at t (the series near the start).
    #[inline]
    fn at_with_acceleration(&self, t: f64) -> (Point, f64) {
        if t <= self.t_series {
            return (self.series(t), self.series_acceleration(t));
        }
        let e = self.chain.exps(t);
        let pt = self.closed(t, self.osc.basis(t), &e);
        (pt, self.forcing(&e) - self.osc.k * pt.x - 2.0 * self.osc.zeta * pt.v)
    }

    /// Every level of the velocity's chain at t, with the lift (level 0, X', and its derivative
    /// from the series near the start, where they are more accurate).
    #[inline]
    fn sample(&self, t: f64) -> Sample<L> {
        if t == 0.0 {
            let mut s = self.chain.sample_with(0.0, (1.0, 0.0), &[1.0; L]);
            (s.x, s.u[0], s.du[0]) = (self.x0, self.v0, self.start_acceleration());
            return s;
        }
        let (e, pq) = (self.chain.exps(t), self.osc.basis(t));
        let mut s = self.chain.sample_with(t, pq, &e);
        if t <= self.t_series {
            let pt = self.series(t);
            s.x = pt.x;
            s.u[0] = pt.v;
            s.du[0] = self.series_acceleration(t);
        } else {
            s.x = self.closed(t, pq, &e).x;
        }
        s
    }

    /// The first window of the walk: the time the Taylor quadratic at the start needs to reach a
    /// watched stop or to turn, or the needle's own time scale.
    fn first_window(&self, slots: &FlightSlots) -> f64 {
        let (x, v, a) = (self.x0, self.v0, self.start_acceleration());
        let mut h = f64::INFINITY;
        if slots.seat.is_some() {
            if let Some(r) = first_root(0.5 * a, v, x) {
                h = h.min(r);
            }
        }
        if slots.lift_stop.is_some() {
            if let Some(r) = first_root(0.5 * a, v, x - 1.0) {
                h = h.min(r);
            }
        }
        if v * a < 0.0 {
            h = h.min(-v / a);
        }
        let scale = 1.0 / self.osc.reach();
        if h.is_finite() && h > 0.0 {
            (1.25 * h).min(scale)
        } else {
            scale
        }
    }
}

impl<const L: usize> FlightPath for ForcedFlight<L> {
    /// X and X' at local time `t` (module docs; the series near the start).
    #[inline]
    fn at(&self, t: f64) -> Point {
        if t <= self.t_series {
            return self.series(t);
        }
        self.closed(t, self.osc.basis(t), &self.chain.exps(t))
    }

    #[inline]
    fn integral(&self, e: &Point) -> f64 {
        if e.t == 0.0 {
            return 0.0;
        }
        let mut forced = self.c * e.t;
        for j in 0..L - 1 {
            forced -= self.a[j] * (-self.r[j] * e.t).exp_m1() / self.r[j];
        }
        (forced - (e.v - self.v0) - 2.0 * self.osc.zeta * (e.x - self.x0)) / self.osc.k
    }

    /// Safeguarded Halley iteration (bisection when a step leaves the bracket), as for a flight
    /// under a constant force, until the step or X - level is at the closed form's rounding.
    fn crossing(&self, level: f64, a: Point, b: Point) -> Point {
        if a.x == level {
            return a;
        }
        if b.x == level {
            return b;
        }
        let rising = a.x < level;
        let (mut lo, mut hi) = (a, b);
        let acc_a = if a.t == 0.0 { self.start_acceleration() } else { self.at_with_acceleration(a.t).1 };
        let mut t = lo.t + first_root(0.5 * acc_a, a.v, a.x - level).unwrap_or(f64::NAN);
        for _ in 0..200 {
            if !(t > lo.t && t < hi.t) {
                t = 0.5 * (lo.t + hi.t);
                if !(t > lo.t && t < hi.t) {
                    break;
                }
            }
            let (p, acc) = self.at_with_acceleration(t);
            let f = p.x - level;
            if f == 0.0 {
                return p;
            }
            if (f < 0.0) == rising {
                lo = p;
            } else {
                hi = p;
            }
            let den = 2.0 * p.v * p.v - f * acc;
            let dt = -2.0 * f * p.v / den;
            if dt.abs() <= 4.0 * f64::EPSILON * t.abs() || f.abs() <= self.noise {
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
}

/// Walk a forced flight's monotone intervals from its start until the first watched event
/// within local time `span`, like [`super::flight::walk`]: its slot, with `pts` holding the
/// interval ends passed (start, turns, the event). None: no event within `span`.
///
/// The time axis is taken in windows that start at the Taylor estimate of the first event and
/// double; in each, the chain isolates every turn (zero of X'), and between two turns X is
/// monotone, so a stop is crossed there if and only if the values at the ends say so (a turn
/// at or beyond a stop is a hit, as without forcing).
pub(super) fn walk_forced<const L: usize>(fl: &ForcedFlight<L>, slots: &FlightSlots, span: f64, pts: &mut Vec<Point>) -> Option<usize> {
    pts.clear();
    let start = fl.start();
    pts.push(start);
    let mut a = start;
    let mut sa = fl.sample(0.0);
    let eval = |t: f64| fl.sample(t);
    let mut h = fl.first_window(slots);
    loop {
        let tb = (a.t + h).min(span);
        let sb = fl.sample(tb);
        let mut hit = None;
        fl.chain.zeros(&sa, &sb, &eval, &mut |z| {
            let b = Point { t: z.t, x: z.x, v: z.u[0] };
            if let Some((k, e)) = stop_crossing(fl, slots, a, b) {
                pts.push(e);
                hit = Some(k);
                return false;
            }
            pts.push(b);
            a = b;
            hit = slots.velocity_zero;
            hit.is_none()
        });
        if hit.is_some() {
            return hit;
        }
        if a.t < tb {
            let b = Point { t: tb, x: sb.x, v: sb.u[0] };
            if let Some((k, e)) = stop_crossing(fl, slots, a, b) {
                pts.push(e);
                return Some(k);
            }
            a = b;
        }
        if tb >= span {
            return None;
        }
        sa = sb;
        h *= 2.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same ODE by classical RK4 at a fine step (the reference).
    fn rk4(zeta: f64, k: f64, f: &Forcing, x0: f64, v0: f64, t_end: f64, n: usize) -> (f64, f64, f64) {
        let force = |t: f64| f.c + (0..f.n).map(|j| f.a[j] * (-f.r[j] * t).exp()).sum::<f64>();
        let rhs = |t: f64, y: [f64; 3]| [y[1], force(t) - k * y[0] - 2.0 * zeta * y[1], y[0]];
        let h = t_end / n as f64;
        let mut y = [x0, v0, 0.0];
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = rhs(t, y);
            let k2 = rhs(t + 0.5 * h, [y[0] + 0.5 * h * k1[0], y[1] + 0.5 * h * k1[1], y[2] + 0.5 * h * k1[2]]);
            let k3 = rhs(t + 0.5 * h, [y[0] + 0.5 * h * k2[0], y[1] + 0.5 * h * k2[1], y[2] + 0.5 * h * k2[2]]);
            let k4 = rhs(t + h, [y[0] + h * k3[0], y[1] + h * k3[1], y[2] + h * k3[2]]);
            for c in 0..3 {
                y[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
            }
        }
        (y[0], y[1], y[2])
    }

    fn forcing(c: f64, terms: &[(f64, f64)]) -> Forcing {
        let mut f = Forcing { c, n: terms.len(), ..Forcing::default() };
        for (j, (a, r)) in terms.iter().enumerate() {
            f.a[j] = *a;
            f.r[j] = *r;
        }
        f
    }

    fn check_flight<const L: usize>(zeta: f64, k: f64, f: &Forcing) {
        let osc = Oscillator::new(zeta, k);
        let fl = ForcedFlight::<L>::new(osc, f, 0.4, 1.5).unwrap();
        for &t in &[1e-3, 0.02, 0.3, 1.1, 3.0] {
            let (x, v, q) = rk4(zeta, k, f, 0.4, 1.5, t, 20_000);
            let p = fl.at(t);
            let scale = 1.0 + f.c.abs();
            assert!((p.x - x).abs() < 1e-11 * scale, "{zeta} {t}: X {} vs {x}", p.x);
            assert!((p.v - v).abs() < 1e-10 * scale, "{zeta} {t}: X' {} vs {v}", p.v);
            assert!((fl.integral(&p) - q).abs() < 1e-11 * scale, "{zeta} {t}: Q {} vs {q}", fl.integral(&p));
            // The series and the closed form agree where both hold, and so do the accelerations.
            if t <= fl.t_series {
                let c = fl.closed(t, osc.basis(t), &fl.chain.exps(t));
                assert!((c.x - p.x).abs() < 1e-14 * scale && (c.v - p.v).abs() < 1e-13 * scale, "{t}: {c:?} {p:?}");
            }
            let acc = fl.at_with_acceleration(t).1;
            let ode = fl.forcing(&fl.chain.exps(t)) - k * p.x - 2.0 * zeta * p.v;
            assert!((acc - ode).abs() < 1e-12 * scale, "{t}: {acc} vs {ode}");
        }
    }

    /// The closed form (and its series near the start) against a fine RK4 solution of the same
    /// ODE: lift, velocity and flow integral, in every damping case, with one to three rates.
    #[test]
    fn a_forced_flight_solves_its_ode() {
        check_flight::<2>(0.05, 1.0, &forcing(-12.0, &[(30.0, 9.7)]));
        check_flight::<4>(0.05, 1.0, &forcing(-11.7, &[(16.6, 9.7), (6.2, 19.4), (-8.0, 4.0)]));
        check_flight::<2>(0.0, 1.0, &forcing(-3.0, &[(5.0, 1.46)]));
        check_flight::<3>(1.5, 1.0, &forcing(-12.0, &[(40.0, 0.9), (-3.0, 30.0)]));
        check_flight::<2>(1.0, 1.0, &forcing(-2.0, &[(4.0, 3.0)]));
        // A rate at a root of D is refused: zeta = 1.5, D(r) = 0 at r = 1.5 +- sqrt(1.25).
        let r = 1.5 + 1.25f64.sqrt();
        assert!(ForcedFlight::<2>::new(Oscillator::new(1.5, 1.0), &forcing(-1.0, &[(1.0, r)]), 0.0, 0.0).is_none());
    }

    /// The walk against brute force: the first stop or turn on a fine grid of the closed form.
    #[test]
    fn the_walk_finds_the_first_event() {
        let slots = FlightSlots { seat: Some(0), lift_stop: Some(1), velocity_zero: None };
        let with_turns = FlightSlots { velocity_zero: Some(2), ..slots };
        // A needle pushed up by a decaying force, turning over under the spring and gas, with
        // start states that rise to the lift stop, turn below it, or fall to the seat.
        let f = forcing(-12.0, &[(40.0, 9.7), (-6.0, 19.4)]);
        let osc = Oscillator::new(0.05, 1.0);
        let mut pts = Vec::new();
        for (x0, v0) in [(0.0, 0.0), (0.0, 3.0), (0.5, 0.0), (0.9, 2.0), (0.2, -1.0), (1.0, 0.0)] {
            let fl = ForcedFlight::<3>::new(osc, &f, x0, v0).unwrap();
            for s in [slots, with_turns] {
                let got = walk_forced(&fl, &s, 50.0, &mut pts);
                let e = *pts.last().unwrap();
                // Brute force on a grid of 1e5 points up to 5.
                let n = 100_000;
                let mut prev = fl.start();
                let mut expect = None;
                for i in 1..=n {
                    let p = fl.at(5.0 * i as f64 / n as f64);
                    if prev.x > 0.0 && p.x <= 0.0 {
                        expect = Some((0, p.t));
                    } else if prev.x < 1.0 && p.x >= 1.0 {
                        expect = Some((1, p.t));
                    } else if s.velocity_zero.is_some() && prev.v * p.v < 0.0 {
                        expect = Some((2, p.t));
                    }
                    if expect.is_some() {
                        break;
                    }
                    prev = p;
                }
                let (k, t) = expect.expect("an event before t = 5");
                assert_eq!(got, Some(k), "{x0} {v0} {s:?}: {pts:?}");
                assert!(e.t <= t && e.t > t - 5.0 / n as f64 - 1e-12, "{x0} {v0}: {e:?} vs {t}");
                match k {
                    0 => assert!(e.x.abs() < 1e-14),
                    1 => assert!((e.x - 1.0).abs() < 1e-14),
                    _ => assert!(e.v.abs() < 1e-12),
                }
            }
        }
    }
}

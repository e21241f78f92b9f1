//! Sums of decaying exponentials on top of a damped oscillation, and all their zeros.
//!
//! g(t) = h(t) + sum_j c_j e^(-r_j t), with h = alpha p + beta q a homogeneous solution of an
//! [`Oscillator`] (docs: [`super::oscillator`]) and r_j >= 0 distinct rates (a constant is the
//! rate 0). The velocity of a forced flight is one (module docs of [`super`]), and so are the
//! event functions of a needle at rest under a decaying coil force (the release and slip
//! margins, the force peak).
//!
//! Zeros, by the generalised Rolle theorem (Polya and Szego, Problems and Theorems in Analysis
//! II, part V, problem 75: the exponential sums are a Chebyshev system): with
//! u_0 = g and u_(i+1) = (D + r_i) u_i (D = d/dt), each step removes one exponential,
//! (D + r) c e^(-s t) = c (r - s) e^(-s t), and u_n is homogeneous, whose zeros are closed form
//! ([`Oscillator::zero_after`]). Since u_(i+1) = e^(-r_i t) D(e^(r_i t) u_i), between two
//! consecutive zeros of u_(i+1) the function e^(r_i t) u_i is strictly monotone: u_i has at most
//! one zero there, and its sign at the two ends says whether it has one. So the zeros of u_n
//! bracket those of u_(n-1), ..., which bracket those of g: every zero of g in an interval is
//! isolated in its own bracket, none can hide between two samples, and a zero that only touches
//! (an extremum exactly at zero) is found when the extremum's value is at or past zero, as in
//! the closed form without forcing. Each bracketed zero is refined by safeguarded Halley
//! iteration (u_i' = u_(i+1) - r_i u_i, and u_n', u_n'' in closed form) to machine precision.

use super::flight::first_root;
use super::oscillator::{Hom, Oscillator};

/// At most this many exponentials (with a constant: three coil rates and the constant of a
/// margin, or three rates in a flight's velocity).
pub(super) const MAX_RATES: usize = 4;

/// g(t) = alpha p(t) + beta q(t) + sum_(j < n) c_j e^(-r_j t).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct ExpSum {
    pub hom: Hom,
    pub n: usize,
    pub c: [f64; MAX_RATES],
    pub r: [f64; MAX_RATES],
}

impl ExpSum {
    /// A sum without homogeneous part: c0 + sum_j c_j e^(-r_j t).
    #[cfg(test)]
    pub fn decaying(c0: f64, c: &[f64], r: &[f64]) -> Self {
        let mut g = ExpSum::default();
        g.push(c0, 0.0);
        for (&cj, &rj) in c.iter().zip(r) {
            g.push(cj, rj);
        }
        g
    }

    /// Add c e^(-r t) (a term with the rate of one already there is merged into it).
    pub fn push(&mut self, c: f64, r: f64) {
        if let Some(j) = self.r[..self.n].iter().position(|&s| s == r) {
            self.c[j] += c;
        } else {
            debug_assert!(self.n < MAX_RATES);
            self.c[self.n] = c;
            self.r[self.n] = r;
            self.n += 1;
        }
    }

    /// The same sum times `s`.
    pub fn scaled(mut self, s: f64) -> Self {
        self.hom = Hom { alpha: s * self.hom.alpha, beta: s * self.hom.beta };
        for c in &mut self.c[..self.n] {
            *c *= s;
        }
        self
    }

    /// The same sum plus the constant `c0`.
    pub fn plus(mut self, c0: f64) -> Self {
        self.push(c0, 0.0);
        self
    }
}

/// The values of every level of a [`Chain`] with `L` levels at one time, with their first two
/// derivatives; `x` is the lift there when the chain is a flight's velocity (NaN otherwise).
#[derive(Clone, Copy, Debug)]
pub(super) struct Sample<const L: usize> {
    pub t: f64,
    pub x: f64,
    pub u: [f64; L],
    pub du: [f64; L],
    pub ddu: [f64; L],
}

/// The levels u_0 = g, u_(i+1) = (D + r_i) u_i of an [`ExpSum`] with L - 1 rates (module
/// docs): level L - 1 is homogeneous.
#[derive(Clone, Copy, Debug)]
pub(super) struct Chain<const L: usize> {
    osc: Oscillator,
    /// The rates r_0 .. r_(L-2) (the last entry is unused).
    r: [f64; L],
    /// Level i: its homogeneous part and its coefficients of e^(-r_j t) (zero for j < i).
    hom: [Hom; L],
    c: [[f64; L]; L],
    /// D u_top and D^2 u_top (homogeneous).
    top_d1: Hom,
    top_d2: Hom,
    /// Every level is free of the homogeneous part (no basis to evaluate).
    decaying: bool,
    /// The rounding of each level's value: a few ulps of its terms at t = 0 (they decay).
    noise: [f64; L],
    /// The levels are evaluated times e^(rho t) (positive: signs, roots and Halley steps do not
    /// change), rho the slowest rate of a decaying sum: the slowest term stays O(1) where all
    /// would underflow (0 for a sum with a homogeneous part).
    rho: f64,
}

/// A scan's answer to each zero it finds: go on, or stop the scan there.
pub(super) type Go = bool;

impl<const L: usize> Chain<L> {
    /// The chain of `g`, which has L - 1 rates.
    pub fn new(osc: Oscillator, g: &ExpSum) -> Self {
        debug_assert_eq!(g.n + 1, L);
        let decaying = g.hom == Hom::default();
        let mut r = [0.0; L];
        let mut c0 = [0.0; L];
        let n = L - 1;
        r[..n].copy_from_slice(&g.r[..n]);
        c0[..n].copy_from_slice(&g.c[..n]);
        let mut rho = 0.0;
        if decaying && n > 0 {
            // The slowest rate last, so that every level keeps it (module docs: level i has the
            // rates j >= i), and the scale e^(rho t) keeps it O(1).
            for i in 1..n {
                let mut k = i;
                while k > 0 && r[k - 1] < r[k] {
                    r.swap(k - 1, k);
                    c0.swap(k - 1, k);
                    k -= 1;
                }
            }
            rho = r[n - 1];
        }
        let mut hom = [Hom::default(); L];
        let mut c = [[0.0; L]; L];
        hom[0] = g.hom;
        c[0] = c0;
        for i in 0..n {
            hom[i + 1] = osc.apply(r[i], hom[i]);
            for j in i + 1..n {
                c[i + 1][j] = c[i][j] * (r[i] - r[j]);
            }
        }
        let top_d1 = osc.apply(0.0, hom[n]);
        let top_d2 = osc.apply(0.0, top_d1);
        let mut noise = [0.0; L];
        for i in 0..L {
            let terms = hom[i].alpha.abs() + hom[i].beta.abs() / osc.reach() + c[i].iter().map(|c| c.abs()).sum::<f64>();
            noise[i] = 4.0 * f64::EPSILON * terms;
        }
        Chain { osc, r, hom, c, top_d1, top_d2, decaying, noise, rho }
    }

    /// e^(-r_j t) for every rate (times e^(rho t), see `rho`).
    #[inline]
    pub fn exps(&self, t: f64) -> [f64; L] {
        let mut e = [0.0; L];
        for j in 0..L - 1 {
            e[j] = (-(self.r[j] - self.rho) * t).exp();
        }
        e
    }

    /// Every level at `t`, from the basis (p, q) and the exponentials `e` at `t` (`exps`; a sum
    /// with a homogeneous part is not scaled, so `e` are the plain e^(-r_j t)).
    #[inline]
    pub fn sample_with(&self, t: f64, (p, q): (f64, f64), e: &[f64; L]) -> Sample<L> {
        let n = L - 1;
        let h = |h: Hom| h.alpha * p + h.beta * q;
        let mut s = Sample { t, x: f64::NAN, u: [0.0; L], du: [0.0; L], ddu: [0.0; L] };
        for i in 0..L {
            let mut v = h(self.hom[i]);
            for j in i..n {
                v += self.c[i][j] * e[j];
            }
            s.u[i] = v;
        }
        s.du[n] = h(self.top_d1);
        s.ddu[n] = h(self.top_d2);
        for i in (0..n).rev() {
            s.du[i] = s.u[i + 1] - self.r[i] * s.u[i];
            s.ddu[i] = s.du[i + 1] - self.r[i] * s.du[i];
        }
        s
    }

    /// Every level at `t`.
    pub fn sample(&self, t: f64) -> Sample<L> {
        let pq = if self.decaying { (0.0, 0.0) } else { self.osc.basis(t) };
        self.sample_with(t, pq, &self.exps(t))
    }

    /// The zeros of g (level 0) in (a.t, b.t], in ascending order, each handed to `found`
    /// (which returns false to stop the scan; then so does this). Every sign change of g is one
    /// zero; a zero where g only touches 0 is one where the computed value is exactly 0 or
    /// changes sign. `eval` evaluates the chain (a flight adds its lift).
    pub fn zeros(
        &self,
        a: &Sample<L>,
        b: &Sample<L>,
        eval: &impl Fn(f64) -> Sample<L>,
        found: &mut impl FnMut(&Sample<L>) -> Go,
    ) -> Go {
        self.scan(L - 1, a, b, eval, found)
    }

    /// The zeros of level 0 in (a.t, b.t], where the levels above `j` have no zero in
    /// (a.t, b.t) (module docs): split at the zeros of level j and go down.
    fn scan(
        &self,
        j: usize,
        a: &Sample<L>,
        b: &Sample<L>,
        eval: &impl Fn(f64) -> Sample<L>,
        found: &mut impl FnMut(&Sample<L>) -> Go,
    ) -> Go {
        let mut lo = *a;
        if j == L - 1 {
            // The homogeneous top: its zeros in closed form.
            while let Some(z) = self.osc.zero_after(self.hom[j], lo.t).filter(|&z| z <= b.t) {
                let zs = if z == b.t { *b } else { eval(z) };
                if !self.split(j, &lo, &zs, eval, found) {
                    return false;
                }
                if z == b.t {
                    return true;
                }
                lo = zs;
            }
        } else if changes_sign(a.u[j], b.u[j]) {
            // At most one zero: e^(r_j t) u_j is monotone here.
            let z = self.refine(j, a, b, eval);
            if !self.split(j, &lo, &z, eval, found) {
                return false;
            }
            lo = z;
        }
        j == 0 || self.scan(j - 1, &lo, b, eval, found)
    }

    /// Level j has a zero at `z` (the end of (a, z]) and none inside: scan the levels below on
    /// (a, z], and hand z on when it is a zero of g.
    fn split(
        &self,
        j: usize,
        a: &Sample<L>,
        z: &Sample<L>,
        eval: &impl Fn(f64) -> Sample<L>,
        found: &mut impl FnMut(&Sample<L>) -> Go,
    ) -> Go {
        if j == 0 {
            found(z)
        } else {
            self.scan(j - 1, a, z, eval, found)
        }
    }

    /// The zero of level j in (a, b], where it changes sign once (`changes_sign`): safeguarded
    /// Halley iteration from the Taylor quadratic at a, bisection when a step leaves the bracket
    /// or the bracket stops shrinking, to machine precision (the step or the value at the
    /// rounding of the level).
    pub fn refine(&self, j: usize, a: &Sample<L>, b: &Sample<L>, eval: &impl Fn(f64) -> Sample<L>) -> Sample<L> {
        if b.u[j] == 0.0 {
            return *b;
        }
        let neg_first = a.u[j] < 0.0;
        let (mut lo, mut hi) = (*a, *b);
        let mut t = lo.t + first_root(0.5 * a.ddu[j], a.du[j], a.u[j]).unwrap_or(f64::NAN);
        let mut width = hi.t - lo.t;
        let mut stalled = 0;
        for _ in 0..200 {
            if !(t > lo.t && t < hi.t) || stalled >= 3 {
                t = 0.5 * (lo.t + hi.t);
                stalled = 0;
                if !(t > lo.t && t < hi.t) {
                    break; // two adjacent floats
                }
            }
            let s = eval(t);
            let f = s.u[j];
            if f == 0.0 {
                return s;
            }
            if (f < 0.0) == neg_first {
                lo = s;
            } else {
                hi = s;
            }
            if hi.t - lo.t <= 0.5 * width {
                width = hi.t - lo.t;
                stalled = 0;
            } else {
                stalled += 1;
            }
            let (d1, d2) = (s.du[j], s.ddu[j]);
            let dt = -2.0 * f * d1 / (2.0 * d1 * d1 - f * d2);
            if f.abs() <= self.noise[j] || (d1 != 0.0 && dt.abs() <= 4.0 * f64::EPSILON * t.abs()) {
                return s;
            }
            t += dt;
        }
        if lo.u[j].abs() <= hi.u[j].abs() {
            lo
        } else {
            hi
        }
    }
}

/// Does a function with these values at the ends of (a, b] have a zero there, given that it has
/// at most one (module docs)? A zero at a itself belongs to the interval before.
#[inline]
pub(super) fn changes_sign(ga: f64, gb: f64) -> bool {
    ga != 0.0 && (gb == 0.0 || (ga < 0.0) != (gb < 0.0))
}

/// The first time in (0, span] where `g` passes to its post-crossing side in direction
/// `rising` (Rising: from < 0 to >= 0; Falling: from > 0 to <= 0): the pre-crossing and the
/// post-crossing side of the root, a few ulps apart (the driver of the numerical path takes the
/// pre-crossing side as the event's time). A start at 0 up to the rounding of the terms, moving
/// through it, crosses at once (the model's own margin there may be on the pre-crossing side of
/// it, so the numerical driver fires it at once). None: no such crossing within `span`.
pub(super) fn first_crossing(osc: Oscillator, g: &ExpSum, rising: bool, span: f64) -> Option<(f64, f64)> {
    // Rising crossings of s g, s = +1 / -1.
    let g = g.scaled(if rising { 1.0 } else { -1.0 });
    match g.n {
        0 => first_rising::<1>(osc, &g, span),
        1 => first_rising::<2>(osc, &g, span),
        2 => first_rising::<3>(osc, &g, span),
        3 => first_rising::<4>(osc, &g, span),
        _ => first_rising::<5>(osc, &g, span),
    }
}

fn first_rising<const L: usize>(osc: Oscillator, g: &ExpSum, span: f64) -> Option<(f64, f64)> {
    let chain = Chain::<L>::new(osc, g);
    let eval = |t: f64| chain.sample(t);
    let start = eval(0.0);
    let rounding = 8.0 * f64::EPSILON * (g.c[..g.n].iter().map(|c| c.abs()).sum::<f64>() + g.hom.alpha.abs());
    if start.u[0].abs() <= rounding && start.du[0] > 0.0 {
        return Some((0.0, 0.0));
    }
    let mut prev = 0.0;
    let mut out = None;
    chain.zeros(&start, &eval(span), &eval, &mut |z| {
        let before = eval(0.5 * (prev + z.t)).u[0];
        if before < 0.0 {
            out = Some((nudge(&eval, z.t, prev, |g| g < 0.0), nudge(&eval, z.t, span, |g| g >= 0.0)));
            return false;
        }
        prev = z.t;
        true
    });
    out
}

/// The time next to `t` (towards `bound`, by steps that double from a few ulps) where level 0
/// satisfies `side`; `t` itself when it does, `bound` when nothing closer does.
fn nudge<const L: usize>(eval: &impl Fn(f64) -> Sample<L>, t: f64, bound: f64, side: impl Fn(f64) -> bool) -> f64 {
    if side(eval(t).u[0]) {
        return t;
    }
    let dir = if bound >= t { 1.0 } else { -1.0 };
    let mut h = 4.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE);
    for _ in 0..64 {
        let s = t + dir * h;
        if (s - bound) * dir >= 0.0 {
            return bound;
        }
        if side(eval(s).u[0]) {
            return s;
        }
        h *= 2.0;
    }
    bound
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The zeros of g in (a, b] through the chain with as many levels as g has rates.
    fn all_zeros(osc: Oscillator, g: &ExpSum, a: f64, b: f64) -> Vec<Sample<5>> {
        let chain = Chain::<5>::new(osc, &padded(g));
        let eval = |t: f64| chain.sample(t);
        let mut out = Vec::new();
        chain.zeros(&eval(a), &eval(b), &eval, &mut |z| {
            out.push(*z);
            true
        });
        out
    }

    /// g with zero terms of new rates up to four rates (a chain of five levels: the zeros are
    /// the same).
    fn padded(g: &ExpSum) -> ExpSum {
        let mut g = *g;
        let mut r = 1000.0;
        while g.n < 4 {
            g.push(0.0, r);
            r += 1000.0;
        }
        g
    }

    /// Brute force: the sign changes of g on a fine grid.
    fn grid_sign_changes<const L: usize>(chain: &Chain<L>, t_max: f64, n: usize) -> Vec<f64> {
        let mut out = Vec::new();
        let mut prev = chain.sample(0.0).u[0];
        for k in 1..=n {
            let t = t_max * k as f64 / n as f64;
            let g = chain.sample(t).u[0];
            if changes_sign(prev, g) {
                out.push(t);
            }
            prev = g;
        }
        out
    }

    /// Every sign change on a fine grid is found, and nothing else, over oscillating and
    /// overdamped homogeneous parts with up to three exponentials that nearly cancel them.
    #[test]
    fn the_chain_finds_every_zero() {
        let cases: Vec<(f64, f64, Hom, Vec<(f64, f64)>)> = vec![
            (0.05, 1.0, Hom { alpha: 1.0, beta: 0.3 }, vec![(-1.2, 3.0)]),
            (0.05, 1.0, Hom { alpha: 0.2, beta: -0.1 }, vec![(-3.0, 0.7), (2.5, 2.0), (0.9, 9.0)]),
            (1.5, 1.0, Hom { alpha: 1.0, beta: -2.0 }, vec![(-2.0, 0.4), (1.5, 5.0)]),
            (1.0, 1.0, Hom { alpha: -1.0, beta: 4.0 }, vec![(1.2, 0.3), (-0.5, 2.2)]),
            (0.0, 1.0, Hom { alpha: 0.0, beta: 1.0 }, vec![(0.3, 0.1)]),
            (0.05, 1.0, Hom::default(), vec![(1.0, 0.0), (-3.0, 1.0), (2.5, 2.0)]),
        ];
        for (zeta, k, hom, terms) in cases {
            let osc = Oscillator::new(zeta, k);
            let mut g = ExpSum { hom, ..ExpSum::default() };
            for (c, r) in &terms {
                g.push(*c, *r);
            }
            let zs = all_zeros(osc, &g, 0.0, 25.0);
            let chain = Chain::<5>::new(osc, &padded(&g));
            let t_max = 25.0;
            let grid = grid_sign_changes(&chain, t_max, 200_000);
            assert_eq!(zs.len(), grid.len(), "{zeta} {hom:?} {terms:?}: {:?} vs {grid:?}", zs.iter().map(|s| s.t).collect::<Vec<_>>());
            for (z, t) in zs.iter().zip(&grid) {
                assert!(z.t <= *t && z.t > t - t_max / 200_000.0 - 1e-12, "{z:?} vs {t}");
                // Machine precision: the value is at the rounding level of its terms.
                let scale = 1.0 + terms.iter().map(|(c, _)| c.abs()).sum::<f64>() + hom.alpha.abs() + hom.beta.abs();
                assert!(z.u[0].abs() < 1e-14 * scale, "{z:?}");
            }
        }
    }

    /// Two zeros closer than any grid: an exponential that nearly touches a damped cosine from
    /// below. The chain finds both when the extremum crosses, none when it stays short.
    #[test]
    fn a_touching_pair_of_zeros_is_found_or_not_exactly() {
        let osc = Oscillator::new(0.0, 1.0);
        // g = cos t - c e^(-t/10): the extremum near t = 2 pi is close to 1 - c e^(-0.628).
        let probe = |c: f64| {
            let mut g = ExpSum { hom: Hom { alpha: 1.0, beta: 0.0 }, ..ExpSum::default() };
            g.push(-c, 0.1);
            g
        };
        // Find the c for which the maximum of cos t - c e^(-t/10) near 2 pi is exactly 0:
        // there d/dt: -sin t + 0.1 c e^(-t/10) = 0 and cos t = c e^(-t/10): tan t = 0.1.
        let t_star = 2.0 * std::f64::consts::PI + 0.1f64.atan();
        let c_star = t_star.cos() / (-0.1 * t_star).exp();
        for (c, n_expected) in [(c_star * (1.0 - 1e-10), 2), (c_star * (1.0 + 1e-10), 0)] {
            let zs = all_zeros(osc, &probe(c), 4.0, 8.0);
            assert_eq!(zs.len(), n_expected, "{c}: {zs:?}");
            for z in &zs {
                assert!((z.t - t_star).abs() < 1e-4, "{z:?}");
            }
        }
    }

    /// A decaying sum whose terms all underflow long before the end of the span: the sign of
    /// its slowest term still decides (the lagged force's peak of a fast decay).
    #[test]
    fn a_crossing_is_found_where_every_term_underflows_later() {
        let osc = Oscillator::new(0.05, 1.0);
        let mut g = ExpSum::default();
        for (c, r) in [(2.115, 136.8), (22.77, 273.7), (-24.14, 52.3)] {
            g.push(c, r);
        }
        let short = first_crossing(osc, &g, false, 1.0).unwrap();
        assert_eq!(first_crossing(osc, &g, false, 68.0), Some(short));
        assert!(short.0 > 0.0 && short.0 < 1e-3);
    }

    #[test]
    fn first_crossing_of_a_decaying_margin() {
        let osc = Oscillator::new(0.05, 1.0);
        // -1 + 3 e^(-t) - 5 e^(-2 t) + 4 e^(-4 t): starts at 1, dips below, rises back? Compare
        // with a grid.
        let g = ExpSum::decaying(-1.0, &[3.0, -5.0, 4.0], &[1.0, 2.0, 4.0]);
        let chain = Chain::<5>::new(osc, &g);
        let grid = grid_sign_changes(&chain, 10.0, 100_000);
        let value = |t: f64| chain.sample(t).u[0];
        let (pre, post) = first_crossing(osc, &g, false, 10.0).unwrap();
        assert!((post - grid[0]).abs() < 1e-4, "{pre} {post} {grid:?}");
        assert!(value(pre) > 0.0 && value(post) <= 0.0 && post - pre < 1e-14, "{pre} {post}");
        match first_crossing(osc, &g, true, 10.0) {
            Some((pre, post)) => {
                assert!(grid.len() >= 2 && (post - grid[1]).abs() < 1e-4);
                assert!(value(pre) < 0.0 && value(post) >= 0.0 && post - pre < 1e-14);
            }
            None => assert!(grid.len() < 2),
        }
        // A constant has no crossing.
        assert!(first_crossing(osc, &ExpSum::decaying(-1.0, &[], &[]), true, 10.0).is_none());
    }
}

//! Event location: sign changes of event functions along a step's interpolant, and a bracketing
//! root finder (Illinois, a regula falsi that halves the stagnant end: superlinear, never leaves
//! its bracket).
//!
//! The root is returned on the *pre-crossing* side of the bracket (docs/numerics.md, fix 1): the
//! event function still has its old sign there, so the reset acts on a state that has not yet
//! passed through the stop or the threshold.

use crate::hybrid::system::Direction;

/// Is `g` on the post-crossing side, for a function that started at `g_start` (off zero)?
#[inline]
fn post_side(dir: Direction, g_start: f64, g: f64) -> bool {
    match dir {
        Direction::Falling => g <= 0.0,
        Direction::Rising => g >= 0.0,
        Direction::Either => {
            if g_start > 0.0 {
                g <= 0.0
            } else {
                g >= 0.0
            }
        }
    }
}

/// Locate the crossing of `g` inside [a, b], where `g(a) = ga` is on the pre-crossing side and
/// `g(b) = gb` on the post-crossing side, to within `tol` in time. Returns the pre-crossing end
/// of the final bracket.
///
/// Regula falsi with the Anderson-Bjorck scaling of a retained end (superlinear where plain
/// Illinois halving stalls on a one-sided approach), a closing probe (a point within tol/2 of an
/// end moves to tol/2 from it, so the bracket collapses in one step once the root is that close),
/// and bisection whenever three iterations failed to halve the bracket.
pub fn locate(mut g: impl FnMut(f64) -> f64, dir: Direction, mut a: f64, mut ga: f64, mut b: f64, mut gb: f64, tol: f64) -> f64 {
    let g_start = ga;
    let half = 0.5 * tol;
    // Which end was replaced last: -1 = b (a retained), +1 = a (b retained).
    let mut replaced = 0i8;
    let mut width_ref = b - a;
    let mut since_halved = 0;
    for _ in 0..200 {
        let w = b - a;
        if w <= tol {
            break;
        }
        let mut c = if since_halved >= 3 || gb == ga { a + 0.5 * w } else { b - gb * (b - a) / (gb - ga) };
        if !(c > a && c < b) {
            c = a + 0.5 * w;
        }
        if c - a < half {
            c = a + half;
        } else if b - c < half {
            c = b - half;
        }
        let gc = g(c);
        if !gc.is_finite() {
            // Cannot judge this point: shrink towards the known pre-crossing end.
            b = c;
            continue;
        }
        if post_side(dir, g_start, gc) {
            if replaced == -1 {
                let m = 1.0 - gc / gb;
                ga *= if m > 0.0 { m } else { 0.5 };
            }
            b = c;
            gb = gc;
            replaced = -1;
        } else {
            if replaced == 1 {
                let m = 1.0 - gc / ga;
                gb *= if m > 0.0 { m } else { 0.5 };
            }
            a = c;
            ga = gc;
            replaced = 1;
        }
        if b - a <= 0.5 * width_ref {
            width_ref = b - a;
            since_halved = 0;
        } else {
            since_halved += 1;
        }
    }
    a
}

/// Reference value of each event function: `None` while the function sits at zero (after a
/// reset, or at the start) and is waiting to move off it.
#[derive(Clone, Debug, Default)]
pub struct EventMemory {
    pub reference: Vec<Option<f64>>,
    /// Zero band of each function: |g| below it counts as "still at zero".
    pub band: Vec<f64>,
}

impl EventMemory {
    pub fn clear(&mut self) {
        self.reference.clear();
        self.band.clear();
    }

    pub fn push(&mut self, g: f64, band: f64) {
        self.band.push(band);
        self.reference.push(if g.abs() > band { Some(g) } else { None });
    }

    /// Advance function `k` to the new sample `g`: returns true when it crosses in `dir`.
    /// A function waiting at zero is armed once |g| leaves its band, with that value as reference.
    #[inline]
    pub fn advance(&mut self, k: usize, dir: Direction, g: f64) -> bool {
        match self.reference[k] {
            Some(g0) => dir.crosses(g0, g),
            None => {
                if g.abs() > self.band[k] {
                    self.reference[k] = Some(g);
                }
                false
            }
        }
    }

    /// [`EventMemory::advance`] and, when it does not cross, [`EventMemory::set`], in one go:
    /// returns the reference value (the pre-crossing sample) when function `k` crosses in `dir`.
    #[inline]
    pub fn sample(&mut self, k: usize, dir: Direction, g: f64) -> Option<f64> {
        let band = self.band[k];
        let r = &mut self.reference[k];
        match *r {
            Some(g0) => {
                if dir.crosses(g0, g) {
                    return Some(g0);
                }
                *r = Some(g);
            }
            None => {
                if g.abs() > band {
                    *r = Some(g);
                }
            }
        }
        None
    }

    /// Accept the sample `g` as the new reference of a function that did not cross.
    #[inline]
    pub fn set(&mut self, k: usize, g: f64) {
        if self.reference[k].is_some() {
            self.reference[k] = Some(g);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn illinois_finds_a_simple_root_on_the_pre_crossing_side() {
        let f = |t: f64| 1.0 - t * t; // root at 1, falling
        let r = locate(f, Direction::Falling, 0.0, 1.0, 3.0, -8.0, 1e-14);
        assert!((r - 1.0).abs() < 1e-13, "{r}");
        assert!(f(r) > 0.0 || r == 1.0, "pre-crossing side: g(r) = {}", f(r));
    }

    #[test]
    fn illinois_handles_a_flat_then_steep_function() {
        let f = |t: f64| (t - 0.3).powi(3) * 1e6; // rising, triple root
        let r = locate(f, Direction::Rising, 0.0, f(0.0), 1.0, f(1.0), 1e-13);
        assert!((r - 0.3).abs() < 1e-9, "{r}");
        assert!(f(r) <= 0.0);
    }

    #[test]
    fn memory_ignores_a_function_at_zero_until_it_moves_off() {
        let mut m = EventMemory::default();
        m.push(0.0, 0.0);
        assert!(!m.advance(0, Direction::Falling, 0.5)); // arms at 0.5
        assert!(m.advance(0, Direction::Falling, -0.1)); // now a real crossing
    }
}

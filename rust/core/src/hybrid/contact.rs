//! A one-degree-of-freedom body between optional stops, with restitution impacts, a resting mode
//! that ends the Zeno cascade, and Coulomb friction with exact stick-slip (Karnopp style).
//!
//! The body's owner (a model's `System`) computes the forces at the current state and passes them
//! in; this module owns the discrete mode machine and its event functions (docs/numerics.md:
//! Modelica's Forward / Stuck / Backward friction state machine, Drake's witness functions):
//! - free flight with direction `s` (+1 / -1): impact at a stop, or the velocity reaching zero;
//! - resting on a stop: leaves when its release margin turns positive;
//! - stuck (v = 0 away from the stops): slips when |applied force| exceeds the static bound.
//!
//! A cascade of impacts at a stop ends at its accumulation point (docs/numerics.md, "Contact
//! mechanics"): once its flights are shorter than the method resolves, the rest of it is summed in
//! closed form ([`Cascade`]) and the body rests on the stop.
//!
//! Forces here are in the owner's units (N for SI models, dimensionless for paper 001's form);
//! accelerations are `force / mass`.

use crate::hybrid::system::{Direction, EventCtx};

/// The landing speed that explicit Euler adds to a flight of a cascade with step `h`: its position
/// lags its velocity by half a step's acceleration, x_n = x(t_n) + a h t_n / 2 on each leg, so a
/// rebound lands (h / 2) (sqrt(a_up a_down) + a_down) faster than it left (a h without friction);
/// the rebound speeds then approach e drift / (1 - r), a numerical bounce that never ends.
#[inline]
fn euler_drift(h: f64, c: &Cascade) -> f64 {
    0.5 * h * ((c.a_up * c.a_down).sqrt() + c.a_down)
}
/// Which stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    Lower,
    Upper,
}

/// The discrete mode of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Moving (or about to move) in direction `s` = +1 or -1; friction opposes `s`.
    Free(i8),
    /// Held on a stop by the net force.
    Resting(Stop),
    /// v = 0 away from the stops, held by static friction.
    Stuck,
}

/// Fixed properties of the body and its stops.
#[derive(Clone, Copy, Debug)]
pub struct ContactConfig {
    pub mass: f64,
    /// Position of the lower stop, if any.
    pub lower: Option<f64>,
    /// Position of the upper stop, if any.
    pub upper: Option<f64>,
    /// Velocity restitution at the lower stop, v+ = -e v- (0 <= e <= 1).
    pub e_lower: f64,
    /// Velocity restitution at the upper stop.
    pub e_upper: f64,
    /// Friction acts: the velocity-zero and slip events are active.
    pub friction: bool,
    /// A rebound slower than this ends the cascade: the body rests, the rest of the cascade summed
    /// (round-off near the stop feeds energy into a cascade below ~1e-6 in X' units; the gas
    /// injector rests at 1e-3, docs/models/gas.md).
    pub rest_speed: f64,
    /// A rebound whose predicted flight 2 v+ / |a| is shorter than `rest_steps` fixed steps also
    /// rests, and with explicit Euler a cascade whose loss per flight is less than
    /// `rest_steps / 2` times the method's drift per flight (docs/numerics.md: explicit Euler
    /// otherwise locks into a numerical bounce).
    pub rest_steps: f64,
}

/// Forces on the body at the current state, computed by the owner.
#[derive(Clone, Copy, Debug, Default)]
pub struct Forces {
    /// Net applied force without friction.
    pub applied: f64,
    /// Kinetic friction magnitude at the current velocity (opposes the direction of motion).
    pub kinetic: f64,
    /// Static (breakaway) friction bound at v = 0.
    pub static_bound: f64,
    /// Leaves the lower stop when this turns positive (default `applied - static_bound`).
    pub release_lower: f64,
    /// Leaves the upper stop when this turns positive (default `-applied - static_bound`).
    pub release_upper: f64,
}

impl Forces {
    /// Forces with the default release margins (the body leaves a stop when the applied force
    /// pulls it away harder than static friction holds it).
    pub fn new(applied: f64, kinetic: f64, static_bound: f64) -> Self {
        Forces {
            applied,
            kinetic,
            static_bound,
            release_lower: applied - static_bound,
            release_upper: -applied - static_bound,
        }
    }
}

/// What kind of contact event fired.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactEvent {
    Impact(Stop),
    VelocityZero,
    Release(Stop),
    Slip(i8),
}

/// The rest of a bounce cascade at a stop, in closed form: the flights that follow an impact
/// with rebound speed `w` while the forces stay what they are at the stop.
///
/// Under a constant force F pushing the body into the stop (harder than static friction, so that
/// it reverses at every apex) and kinetic friction F_k, a flight away from the stop decelerates at
/// a_up = (F + F_k) / m and falls back at a_down = (F - F_k) / m: a rebound at speed w reaches
/// H = w^2 / (2 a_up) after w / a_up and lands after a further w / sqrt(a_up a_down), at speed
/// w sqrt(a_down / a_up). The impact's restitution v+ = -e v- (paper 001, eq. 12: e = sqrt(xi))
/// makes the next rebound r w with r = e sqrt(a_down / a_up) < 1: the rebound speeds, flight times
/// and apex heights form geometric sequences (ratios r, r and r^2), so the cascade's total time and
/// its excursion from the stop are geometric series:
///
/// ```text
/// duration  = w c / (1 - r),                 c = 1 / a_up + 1 / sqrt(a_up a_down)
/// excursion = integral |x - stop| dt = w^3 c / (3 a_up) / (1 - r^3)
/// ```
///
/// (a flight's excursion is (2/3) H times its duration, as for any parabola). The body comes to
/// rest at the accumulation point, `duration` after the impact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cascade {
    /// The stop the cascade ends on.
    pub stop: Stop,
    /// The time from the impact to the accumulation point (the sum of all remaining flights).
    pub duration: f64,
    /// The integral of |x - stop| over the remaining flights.
    pub excursion: f64,
    /// The ratio r of successive rebound speeds.
    pub ratio: f64,
    /// The decelerations away from the stop and back to it.
    pub a_up: f64,
    pub a_down: f64,
}

impl Cascade {
    /// The cascade that follows a rebound at speed `w` >= 0 with restitution `e` in [0, 1), under
    /// the constant decelerations `a_up` (away from the stop) and `a_down` (back to it), both > 0.
    /// None when the flights do not shrink (r >= 1) or an input is out of range.
    pub fn new(stop: Stop, w: f64, a_up: f64, a_down: f64, e: f64) -> Option<Cascade> {
        if !(w >= 0.0 && a_up > 0.0 && a_down > 0.0 && (0.0..1.0).contains(&e)) || !(w.is_finite() && a_up.is_finite()) {
            return None;
        }
        let ratio = e * (a_down / a_up).sqrt();
        if !(ratio < 1.0) {
            return None;
        }
        let c = 1.0 / a_up + 1.0 / (a_up * a_down).sqrt();
        let duration = w * c / (1.0 - ratio);
        let excursion = w * w * w * c / (3.0 * a_up) / (1.0 - ratio * ratio * ratio);
        Some(Cascade { stop, duration, excursion, ratio, a_up, a_down })
    }
}

/// The body's mode machine.
#[derive(Clone, Copy, Debug)]
pub struct Contact {
    pub cfg: ContactConfig,
    pub motion: Motion,
    /// The cascade summed at the last rest that ended one (see [`Cascade`]); None after any other
    /// event. The owner adds what the remaining flights would have changed (the gas injector: the
    /// flow through the needle's excursion from the seat).
    pub cascade: Option<Cascade>,
}

/// How many event resolutions ([`EventCtx::time_resolution`]) make one instant: events closer than
/// this count as simultaneous for the Zeno guard (`crate::solver::EventClock`), and a flight of
/// a cascade shorter than this is below what the driver resolves (docs/numerics.md).
pub const INSTANT_RESOLUTIONS: f64 = 1e3;

impl Contact {
    pub fn new(cfg: ContactConfig, motion: Motion) -> Self {
        Contact { cfg, motion, cascade: None }
    }

    /// Acceleration in the current mode at position `x`, velocity `v`: zero while resting or
    /// stuck.
    ///
    /// In free flight a body at exactly zero velocity (just slipped, released from a stop or
    /// reversed: those resets set v = 0) is not accelerated against its direction `s` while
    /// static friction or the stop it leaves still holds it (Karnopp). The events that release a
    /// body land on their pre-crossing side, where the applied force falls short of the bound by
    /// round-off; without this rule the body would stick again at once, or sink into its stop,
    /// for ever. Only v == 0 counts: trial stages past a genuine reversal must see the smooth
    /// law, or the step's interpolant (and the event located on it) is spoiled.
    #[inline]
    pub fn acceleration(&self, f: &Forces, x: f64, v: f64) -> f64 {
        match self.motion {
            Motion::Free(s) => {
                let s = s as f64;
                let fr = if self.cfg.friction { f.kinetic * s } else { 0.0 };
                let a = (f.applied - fr) / self.cfg.mass;
                if v == 0.0 && s * a < 0.0 {
                    let held_by_friction = self.cfg.friction && f.applied.abs() <= f.static_bound;
                    let held_by_stop = if s > 0.0 {
                        self.cfg.lower.is_some_and(|lo| x <= lo)
                    } else {
                        self.cfg.upper.is_some_and(|hi| x >= hi)
                    };
                    if held_by_friction || held_by_stop {
                        return 0.0;
                    }
                }
                a
            }
            _ => 0.0,
        }
    }

    /// Number of event functions active in the current mode.
    #[inline]
    pub fn n_events(&self) -> usize {
        match self.motion {
            Motion::Free(_) => {
                self.cfg.lower.is_some() as usize
                    + self.cfg.upper.is_some() as usize
                    + self.cfg.friction as usize
            }
            Motion::Resting(_) => 1,
            Motion::Stuck => 2,
        }
    }

    /// Which event index `k` is in the current mode.
    #[inline]
    pub fn kind(&self, k: usize) -> ContactEvent {
        match self.motion {
            Motion::Free(_) => {
                let mut slots = [ContactEvent::VelocityZero; 3];
                let mut n = 0;
                if self.cfg.lower.is_some() {
                    slots[n] = ContactEvent::Impact(Stop::Lower);
                    n += 1;
                }
                if self.cfg.upper.is_some() {
                    slots[n] = ContactEvent::Impact(Stop::Upper);
                }
                slots[k.min(2)]
            }
            Motion::Resting(stop) => ContactEvent::Release(stop),
            Motion::Stuck => ContactEvent::Slip(if k == 0 { 1 } else { -1 }),
        }
    }

    /// Event function `k` at position `x`, velocity `v` and forces `f`.
    #[inline]
    pub fn event(&self, k: usize, x: f64, v: f64, f: &Forces) -> (f64, Direction) {
        match self.kind(k) {
            ContactEvent::Impact(Stop::Lower) => (x - self.cfg.lower.unwrap_or(f64::NEG_INFINITY), Direction::Falling),
            ContactEvent::Impact(Stop::Upper) => (self.cfg.upper.unwrap_or(f64::INFINITY) - x, Direction::Falling),
            ContactEvent::VelocityZero => {
                let s = match self.motion {
                    Motion::Free(s) => s as f64,
                    _ => 1.0,
                };
                (s * v, Direction::Falling)
            }
            ContactEvent::Release(Stop::Lower) => (f.release_lower, Direction::Rising),
            ContactEvent::Release(Stop::Upper) => (f.release_upper, Direction::Rising),
            ContactEvent::Slip(s) => (s as f64 * f.applied - f.static_bound, Direction::Rising),
        }
    }

    /// Apply event `k`: updates the mode and `x`, `v`. `f` are the forces at the event state
    /// (evaluated by the owner at v = 0 where the event leaves the body at rest).
    pub fn apply(&mut self, k: usize, x: &mut f64, v: &mut f64, f: &Forces, ctx: &EventCtx) -> &'static str {
        match self.kind(k) {
            ContactEvent::Impact(stop) => {
                let (pos, e, release, sign) = match stop {
                    Stop::Lower => (self.cfg.lower.unwrap_or(*x), self.cfg.e_lower, f.release_lower, 1.0),
                    Stop::Upper => (self.cfg.upper.unwrap_or(*x), self.cfg.e_upper, f.release_upper, -1.0),
                };
                // The root is located on the pre-crossing side; place the body on the stop.
                *x = pos;
                // Paper 001 eq. 12: v+ = -e v-.
                let rebound = e * v.abs();
                let m = self.cfg.mass;
                let kinetic = if self.cfg.friction { f.kinetic } else { 0.0 };
                // Deceleration of the rebound (its first leg lasts rebound / a_up).
                let a_up = (f.applied.abs() + kinetic) / m;
                let cascade = self.cascade_after(stop, rebound, f);
                let unresolved = match ctx.fixed_step {
                    Some(h) => {
                        // A flight of fewer than `rest_steps` steps (a rebound slower than
                        // rest_steps / 2 steps' worth of its deceleration); or, for explicit
                        // Euler, a cascade whose loss per flight, (1 - r) w, is less than
                        // rest_steps / 2 times the speed the method adds per flight.
                        let short = 2.0 * rebound < self.cfg.rest_steps * h * a_up;
                        let drifts = ctx.first_order
                            && cascade.is_some_and(|c| 2.0 * (1.0 - c.ratio) * rebound < self.cfg.rest_steps * e * euler_drift(h, &c));
                        short || drifts
                    }
                    // A first leg shorter than one instant of the driver (the Zeno tail).
                    None => rebound < INSTANT_RESOLUTIONS * ctx.time_resolution * a_up,
                };
                if (rebound <= self.cfg.rest_speed || unresolved) && release <= 0.0 {
                    *v = 0.0;
                    self.motion = Motion::Resting(stop);
                    self.cascade = cascade;
                    match stop {
                        Stop::Lower => "rest_lower",
                        Stop::Upper => "rest_upper",
                    }
                } else {
                    *v = sign * rebound;
                    self.motion = Motion::Free(sign as i8);
                    self.cascade = None;
                    match stop {
                        Stop::Lower => "impact_lower",
                        Stop::Upper => "impact_upper",
                    }
                }
            }
            ContactEvent::VelocityZero => {
                *v = 0.0;
                self.cascade = None;
                self.motion = self.after_zero_velocity(f);
                match self.motion {
                    Motion::Stuck => "stick",
                    _ => "reverse",
                }
            }
            ContactEvent::Release(stop) => {
                *v = 0.0;
                self.cascade = None;
                self.motion = Motion::Free(if stop == Stop::Lower { 1 } else { -1 });
                match stop {
                    Stop::Lower => "release_lower",
                    Stop::Upper => "release_upper",
                }
            }
            ContactEvent::Slip(s) => {
                *v = 0.0;
                self.cascade = None;
                self.motion = Motion::Free(s);
                "slip"
            }
        }
    }

    /// The cascade that a rebound at speed `w` from `stop` begins under the forces `f` at the stop
    /// ([`Cascade`]): None unless the applied force pushes the body back into the stop harder
    /// than static friction holds it at the apex (else it sticks there), and the apex stays
    /// below the other stop.
    fn cascade_after(&self, stop: Stop, w: f64, f: &Forces) -> Option<Cascade> {
        let (into, e) = match stop {
            Stop::Lower => (-f.applied, self.cfg.e_lower),
            Stop::Upper => (f.applied, self.cfg.e_upper),
        };
        let (kinetic, hold) = if self.cfg.friction { (f.kinetic, f.static_bound) } else { (0.0, 0.0) };
        if !(into > hold) {
            return None;
        }
        let m = self.cfg.mass;
        let a_up = (into + kinetic) / m;
        if let (Some(lo), Some(hi)) = (self.cfg.lower, self.cfg.upper) {
            if !(w * w < 2.0 * a_up * (hi - lo)) {
                return None;
            }
        }
        Cascade::new(stop, w, a_up, (into - kinetic) / m, e)
    }

    /// The mode after the velocity reaches zero away from the stops (Karnopp): stick while the
    /// applied force is within the static bound, otherwise move the way the force pushes.
    pub fn after_zero_velocity(&self, f: &Forces) -> Motion {
        if !self.cfg.friction {
            return Motion::Free(if f.applied >= 0.0 { 1 } else { -1 });
        }
        if f.applied > f.static_bound {
            Motion::Free(1)
        } else if f.applied < -f.static_bound {
            Motion::Free(-1)
        } else {
            Motion::Stuck
        }
    }

    /// Mode for a body starting at `x` with velocity `v` under forces `f`.
    pub fn initial_motion(cfg: &ContactConfig, x: f64, v: f64, f: &Forces) -> Motion {
        let probe = Contact::new(*cfg, Motion::Stuck);
        if v > 0.0 {
            return Motion::Free(1);
        }
        if v < 0.0 {
            return Motion::Free(-1);
        }
        if cfg.lower == Some(x) && f.release_lower <= 0.0 {
            return Motion::Resting(Stop::Lower);
        }
        if cfg.upper == Some(x) && f.release_upper <= 0.0 {
            return Motion::Resting(Stop::Upper);
        }
        probe.after_zero_velocity(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The remaining flights of a cascade, one by one: up at `a_up` to H = w^2 / (2 a_up), back
    /// at `a_down`, rebound e times the landing speed (paper 001 eq. 12), until the rebound is
    /// below 1e-100 (the rest adds below 1e-100 of it); their total time and the integral of the height (each leg from its own
    /// parabola, w t - a_up t^2 / 2 up and H - a_down t^2 / 2 down).
    fn flights(w: f64, a_up: f64, a_down: f64, e: f64) -> (f64, f64, usize) {
        let (mut w, mut time, mut area, mut n) = (w, 0.0, 0.0, 0);
        while w > 1e-100 {
            let (t_up, h) = (w / a_up, w * w / (2.0 * a_up));
            let t_down = (2.0 * h / a_down).sqrt();
            time += t_up + t_down;
            area += (w * t_up * t_up / 2.0 - a_up * t_up.powi(3) / 6.0) + (h * t_down - a_down * t_down.powi(3) / 6.0);
            w = e * a_down * t_down;
            n += 1;
        }
        (time, area, n)
    }

    #[test]
    fn a_cascade_sums_its_geometric_flights_exactly() {
        for (w, a_up, a_down, e) in [(1.0, 9.81, 9.81, 0.5), (0.3, 42.0, 39.6, 0.969_f64.sqrt()), (2e-3, 5.0, 0.2, 0.999_f64.sqrt()), (7.0, 1.0, 1.0, 0.9)] {
            let c = Cascade::new(Stop::Lower, w, a_up, a_down, e).unwrap();
            let (time, area, n) = flights(w, a_up, a_down, e);
            assert!(n > 100, "{n}");
            assert!((c.duration - time).abs() < 1e-12 * time, "duration {} vs {time}", c.duration);
            assert!((c.excursion - area).abs() < 1e-12 * area, "excursion {} vs {area}", c.excursion);
            assert_eq!(c.ratio, e * (a_down / a_up).sqrt());
        }
        // Flights that do not shrink, and forces that do not bring the body back, are no cascade.
        assert!(Cascade::new(Stop::Lower, 1.0, 1.0, 1.0, 1.0).is_none());
        assert!(Cascade::new(Stop::Upper, 1.0, 1.0, 0.0, 0.5).is_none());
        assert_eq!(Cascade::new(Stop::Upper, 0.0, 1.0, 1.0, 0.5).map(|c| c.duration), Some(0.0));
    }

    fn ball(friction: f64, upper: Option<f64>) -> Contact {
        let cfg = ContactConfig {
            mass: 2.0,
            lower: Some(0.0),
            upper,
            e_lower: 0.9,
            e_upper: 0.9,
            friction: friction > 0.0,
            rest_speed: 0.0,
            rest_steps: 20.0,
        };
        Contact::new(cfg, Motion::Free(-1))
    }

    #[test]
    fn an_unresolved_impact_rests_with_the_rest_of_its_cascade() {
        let adaptive = EventCtx { fixed_step: None, time_resolution: 1e-12, first_order: false };
        // Pushed into the seat by 10 N against 4 N of friction: up at 7, down at 3 m/s^2.
        let f = Forces::new(-10.0, 4.0, 4.0);
        let (mut x, mut v) = (0.0, -1e-9);
        let mut c = ball(4.0, Some(1.0));
        assert_eq!(c.apply(0, &mut x, &mut v, &f, &adaptive), "rest_lower");
        let tail = c.cascade.expect("a cascade");
        assert_eq!(tail, Cascade::new(Stop::Lower, 0.9 * 1e-9, 7.0, 3.0, 0.9).unwrap());
        // A resolved one rebounds, and records none.
        let (mut x, mut v) = (0.0, -1.0);
        c.motion = Motion::Free(-1);
        assert_eq!(c.apply(0, &mut x, &mut v, &f, &adaptive), "impact_lower");
        assert!(c.cascade.is_none() && (v - 0.9).abs() < 1e-15);
        // Held by friction at the apex (|F| <= static bound): the body would stick, no cascade.
        let (mut x, mut v) = (0.0, -1e-9);
        let mut c = ball(4.0, Some(1.0));
        assert_eq!(c.apply(0, &mut x, &mut v, &Forces::new(-3.0, 4.0, 4.0), &adaptive), "rest_lower");
        assert!(c.cascade.is_none());
    }

    #[test]
    fn explicit_euler_rests_where_its_drift_rivals_the_cascade_loss() {
        // Frictionless, 1 kg: a = 10, e = 0.99 (r = e); Euler at h = 1e-3 adds a h = 0.01 per
        // flight. A rebound at 1 m/s loses 0.01 per flight: the drift is as large, it rests; at
        // 100 m/s (a flight of 20 000 steps, no upper stop) it bounces on.
        let euler = EventCtx { fixed_step: Some(1e-3), time_resolution: 1e-12, first_order: true };
        let rk4 = EventCtx { first_order: false, ..euler };
        let f = Forces::new(-20.0, 0.0, 0.0);
        let mut c = ball(0.0, None);
        c.cfg.e_lower = 0.99;
        for (ctx, speed, label) in [(euler, 1.0 / 0.99, "rest_lower"), (rk4, 1.0 / 0.99, "impact_lower"), (euler, 100.0, "impact_lower")] {
            let (mut x, mut v) = (0.0, -speed);
            c.motion = Motion::Free(-1);
            assert_eq!(c.apply(0, &mut x, &mut v, &f, &ctx), label, "{ctx:?} at {speed}");
        }
    }
}

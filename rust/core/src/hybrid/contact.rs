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
//! Forces here are in the owner's units (N for SI models, dimensionless for paper 001's form);
//! accelerations are `force / mass`.

use crate::hybrid::system::{Direction, EventCtx};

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
    /// A rebound slower than this ends the cascade: the body rests (docs/models/gas.md: ~1e-6
    /// in X' units; below it round-off near the stop feeds energy into the cascade).
    pub rest_speed: f64,
    /// A rebound whose predicted flight 2 v+ / |a| is shorter than `rest_steps` fixed steps also
    /// rests (docs/numerics.md: explicit Euler otherwise locks into a numerical bounce).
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

/// The body's mode machine.
#[derive(Clone, Copy, Debug)]
pub struct Contact {
    pub cfg: ContactConfig,
    pub motion: Motion,
}

impl Contact {
    pub fn new(cfg: ContactConfig, motion: Motion) -> Self {
        Contact { cfg, motion }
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
                        self.cfg.lower.map_or(false, |lo| x <= lo)
                    } else {
                        self.cfg.upper.map_or(false, |hi| x >= hi)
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
                let rebound = e * v.abs();
                // Predicted flight time under the current acceleration away from the stop.
                let a_back = (f.applied.abs() + f.kinetic) / self.cfg.mass;
                // A flight shorter than the method can resolve ends the cascade: `rest_steps`
                // fixed steps, or 100 times the event time resolution (the Zeno tail).
                let min_flight = match ctx.fixed_step {
                    Some(h) => self.cfg.rest_steps * h,
                    None => 100.0 * ctx.time_resolution,
                };
                let short_flight = 2.0 * rebound < min_flight * a_back;
                if (rebound <= self.cfg.rest_speed || short_flight) && release <= 0.0 {
                    *v = 0.0;
                    self.motion = Motion::Resting(stop);
                    match stop {
                        Stop::Lower => "rest_lower",
                        Stop::Upper => "rest_upper",
                    }
                } else {
                    *v = sign * rebound;
                    self.motion = Motion::Free(sign as i8);
                    match stop {
                        Stop::Lower => "impact_lower",
                        Stop::Upper => "impact_upper",
                    }
                }
            }
            ContactEvent::VelocityZero => {
                *v = 0.0;
                self.motion = self.after_zero_velocity(f);
                match self.motion {
                    Motion::Stuck => "stick",
                    _ => "reverse",
                }
            }
            ContactEvent::Release(stop) => {
                *v = 0.0;
                self.motion = Motion::Free(if stop == Stop::Lower { 1 } else { -1 });
                match stop {
                    Stop::Lower => "release_lower",
                    Stop::Upper => "release_upper",
                }
            }
            ContactEvent::Slip(s) => {
                *v = 0.0;
                self.motion = Motion::Free(s);
                "slip"
            }
        }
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
        let probe = Contact { cfg: *cfg, motion: Motion::Stuck };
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

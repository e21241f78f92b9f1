//! A body on a line with exact solutions in its special cases, for tests and the demo:
//!
//! ```text
//! m x'' = -k x - c x' + f0 - friction,     optional stops with restitution
//! ```
//!
//! - harmonic oscillator: k > 0, no friction, no stops;
//! - bouncing ball: k = 0, f0 = -m g, a floor at 0 with restitution e;
//! - Coulomb block: friction mu m g, with or without a spring.
//!
//! State: [x, v].

use crate::hybrid::contact::{Contact, ContactConfig, Forces, Motion};
use crate::error::{check_range, SolveError};
use crate::hybrid::system::{Direction, EventCtx, EventOutcome, State, System};

/// Parameters of the test body.
#[derive(Clone, Copy, Debug)]
pub struct OscillatorParams {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    /// Constant applied force (e.g. -m g).
    pub force: f64,
    /// Coulomb friction force (kinetic = static).
    pub friction: f64,
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub e_lower: f64,
    pub e_upper: f64,
    /// Rebound speed below which the body rests on a stop.
    pub rest_speed: f64,
}

impl Default for OscillatorParams {
    fn default() -> Self {
        OscillatorParams {
            mass: 1.0,
            stiffness: 0.0,
            damping: 0.0,
            force: 0.0,
            friction: 0.0,
            lower: None,
            upper: None,
            e_lower: 1.0,
            e_upper: 1.0,
            rest_speed: 1e-9,
        }
    }
}

impl OscillatorParams {
    pub fn validate(&self) -> Result<(), SolveError> {
        check_range("mass", self.mass, f64::MIN_POSITIVE, f64::MAX)?;
        check_range("stiffness", self.stiffness, 0.0, f64::MAX)?;
        check_range("damping", self.damping, 0.0, f64::MAX)?;
        check_range("force", self.force, -f64::MAX, f64::MAX)?;
        check_range("friction", self.friction, 0.0, f64::MAX)?;
        check_range("restitution e_lower", self.e_lower, 0.0, 1.0)?;
        check_range("restitution e_upper", self.e_upper, 0.0, 1.0)?;
        check_range("rest_speed", self.rest_speed, 0.0, f64::MAX)?;
        if let (Some(lo), Some(hi)) = (self.lower, self.upper) {
            if !(lo < hi) {
                return Err(SolveError::InvalidInput(format!("lower stop {lo} must be below upper stop {hi}")));
            }
        }
        for (name, v) in [("lower", self.lower), ("upper", self.upper)] {
            if let Some(v) = v {
                check_range(name, v, -f64::MAX, f64::MAX)?;
            }
        }
        Ok(())
    }
}

/// The test body as a hybrid system.
#[derive(Clone, Debug)]
pub struct Oscillator {
    pub p: OscillatorParams,
    pub contact: Contact,
}

impl Oscillator {
    /// A body starting at (x0, v0); fails when the start lies outside the stops.
    pub fn new(p: OscillatorParams, x0: f64, v0: f64) -> Result<Self, SolveError> {
        p.validate()?;
        check_range("x0", x0, p.lower.unwrap_or(-f64::MAX), p.upper.unwrap_or(f64::MAX))?;
        check_range("v0", v0, -f64::MAX, f64::MAX)?;
        let cfg = ContactConfig {
            mass: p.mass,
            lower: p.lower,
            upper: p.upper,
            e_lower: p.e_lower,
            e_upper: p.e_upper,
            friction: p.friction > 0.0,
            rest_speed: p.rest_speed,
            rest_steps: 20.0,
        };
        let mut osc = Oscillator { p, contact: Contact::new(cfg, Motion::Stuck) };
        let f = osc.forces(&State::<2>::new(x0, v0));
        osc.contact.motion = Contact::initial_motion(&cfg, x0, v0, &f);
        Ok(osc)
    }

    #[inline]
    fn forces(&self, y: &State<2>) -> Forces {
        let applied = -self.p.stiffness * y[0] - self.p.damping * y[1] + self.p.force;
        Forces::new(applied, self.p.friction, self.p.friction)
    }

    /// Mechanical energy: kinetic + spring + potential of the constant force.
    pub fn energy(&self, y: &State<2>) -> f64 {
        0.5 * self.p.mass * y[1] * y[1] + 0.5 * self.p.stiffness * y[0] * y[0] - self.p.force * y[0]
    }
}

impl System<2> for Oscillator {
    #[inline]
    fn rhs(&self, _t: f64, y: &State<2>) -> State<2> {
        let a = self.contact.acceleration(&self.forces(y), y[0], y[1]);
        match self.contact.motion {
            Motion::Free(_) => State::<2>::new(y[1], a),
            _ => State::<2>::zeros(),
        }
    }

    fn n_events(&self) -> usize {
        self.contact.n_events()
    }

    fn event(&self, k: usize, _t: f64, y: &State<2>) -> (f64, Direction) {
        self.contact.event(k, y[0], y[1], &self.forces(y))
    }

    fn apply_event(&mut self, k: usize, _t: f64, y: &mut State<2>, ctx: &EventCtx) -> EventOutcome {
        let f = self.forces(&State::<2>::new(y[0], 0.0));
        let (mut x, mut v) = (y[0], y[1]);
        let label = self.contact.apply(k, &mut x, &mut v, &f, ctx);
        y[0] = x;
        y[1] = v;
        EventOutcome::go(label)
    }
}

//! jetcore-core: integrators, an exact event layer, contact mechanics and the injector models.
//!
//! Layout (one concept per module, in the spirit of diffrax's terms / solvers / events split):
//! - [`system`]: what a hybrid system declares (right-hand side, event functions, resets);
//! - [`solver`]: the steppers (Euler, RK4, DOPRI5) behind one trait and the driver loop;
//! - [`events`]: sign-change detection on step interpolants and the bracketing root finder;
//! - [`contact`]: a 1-DOF body between stops: restitution impacts, Zeno rest, Coulomb stick-slip;
//! - [`testsystems`]: systems with exact solutions (harmonic oscillator, bouncing ball, Coulomb block);
//! - [`models`]: the gas injector (paper 001) and the needle-free jet injector (paper 000);
//! - [`sweep`]: parallel sweeps (rayon) with per-item status instead of panics.

pub mod contact;
pub mod custom;
pub mod error;
pub mod events;
pub mod expr;
pub mod models;
pub mod record;
pub mod solver;
pub mod sweep;
pub mod system;
pub mod testsystems;

pub use error::SolveError;
pub use solver::{integrate, Method, Options, Solution, Stats};
pub use system::{Direction, EventCtx, EventOutcome, Observer, State, System};

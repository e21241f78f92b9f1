//! jetcore-core: integrators, an exact event layer, contact mechanics and the injector models.
//!
//! Layout (one concept per module, in the spirit of diffrax's terms / solvers / events split):
//! - [`hybrid`]: what a hybrid system declares (`system`: right-hand side, event functions,
//!   resets), sign-change detection on step interpolants with the bracketing root finder
//!   (`events`), a 1-DOF body between stops with restitution impacts, Zeno rest and Coulomb
//!   stick-slip (`contact`), and the recording observer (`record`);
//! - [`solver`]: the steppers (Euler, RK4, DOPRI5, RODAS) behind one trait, the one [`Method`] type that
//!   names them, and the driver loop;
//! - [`testsystems`]: systems with exact solutions (harmonic oscillator, bouncing ball, Coulomb block);
//! - [`models`]: the gas injector (paper 001) and the needle-free jet injector (paper 000);
//! - [`sweep`]: parallel sweeps (rayon) with per-item status instead of panics.

// Clippy lints allowed on purpose: comparisons are written negated where a NaN must fail them
// (`!(x > 0.0)` refuses a NaN, `x <= 0.0` would let it through), and sums over parallel
// coefficient arrays are indexed as the formulas are written.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool, clippy::needless_range_loop)]

pub mod custom;
pub mod error;
pub mod expr;
pub mod hybrid;
pub mod models;
pub mod solver;
pub mod sweep;
pub mod testsystems;

pub use error::SolveError;
pub use solver::{integrate, Method, Options, Solution, Stats};
pub use hybrid::system::{Direction, EventCtx, EventOutcome, Observer, State, System};

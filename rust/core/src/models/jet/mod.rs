//! Needle-free jet injector (paper 000, docs/models/jet.md): a Lorentz-force motor drives a
//! compliant piston into a fluid-filled ampoule; the jet leaves through a 96 um orifice.
//!
//! - [`params`]: the default parameter set (paper + the chosen values of docs/models/jet.md) and its validation;
//! - [`drive`]: the drive voltage (step or sampled waveform), breakpoints as time events;
//! - [`effects`]: the optional effects of docs/effects.md and the user-term hook;
//! - [`friction`]: eqs. 3-5, regularised or exact stick-slip;
//! - [`creep`]: the tip on its slow manifold inside a stiff band of eq. 5;
//! - [`orifice`]: the jet speed law (eq. 8, laminar below a tiny transition pressure);
//! - [`state`]: the state vector's layout and units;
//! - [`model`]: [`JetInjector`], the hybrid system (eqs. 1-2, 7-8, coil circuit);
//! - [`shot`]: one run with trajectories and the shot summary;
//! - [`energy`]: the energy audit of a run;
//! - [`mod@steady`]: the steady sliding state in closed form;
//! - [`mod@sweep`]: parallel sweeps over voltages and parameter sets;
//! - [`quadrature`]: Gauss-Legendre rules on step interpolants.

pub mod creep;
pub mod drive;
pub mod effects;
pub mod energy;
pub mod friction;
pub mod model;
pub mod orifice;
pub mod params;
pub mod quadrature;
pub mod shot;
pub mod state;
pub mod steady;
pub mod sweep;

#[cfg(test)]
mod tests;

pub use drive::Drive;
pub use effects::{ExtraTerms, JetExtraTerms};
pub use energy::EnergyBudget;
pub use friction::FrictionModel;
pub use model::{JetInjector, JetTerms, SharedExtra};
pub use params::{JetParams, ParamSpec, PARAM_SPECS};
pub use shot::{simulate, JetEvent, JetShot, ShotSummary, SimOptions, Trajectory};
pub use state::{JetState, JetVars, JET_N};
pub use steady::{steady_state, SteadyState};
pub use sweep::{sweep, sweep_step_voltages, JetCase};
pub mod predict;

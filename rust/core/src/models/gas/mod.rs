//! Gas injector (paper 001, docs/models/gas.md).
//!
//! - [`params`]: physical (SI) and dimensionless parameter sets, conversions, validation;
//! - [`effects`]: the optional mechanisms of docs/effects.md (all off by default);
//! - [`extra`]: the slot for user-defined terms (needle force, coil voltage, flow-area factor);
//! - [`model`]: the dimensionless hybrid system (eqs. 10, 12, 13, 16, closed-seat hold);
//! - [`closing`]: the closing phase (after the pulse) in closed form, where it is linear (a
//!   constant or a decaying coil force);
//! - [`si`]: the same base model in SI, to check the nondimensionalisation;
//! - [`output`]: trajectories, event log, the recording observer;
//! - [`chart`]: one injection, injected mass, the chart (opening once, closing phases in
//!   parallel) and 2-D sweeps.
pub mod chart;
pub mod closing;
pub mod effects;
pub mod extra;
pub mod model;
pub mod output;
pub mod params;
pub mod predict;
pub mod si;
pub mod specs;
#[cfg(test)]
mod tests;

pub use chart::{chart, injected_mass_mg, simulate, sweep, sweep_pressures, Closing, PulsedInjector, PAPER_EULER, RunConfig, SweepItem};
pub use effects::{GasEffects, GAS_EFFECTS, RAIL_REGULATOR_TAU_MS};
pub use extra::{GasExtraTerms, GasInputs};
pub use model::{GasInjector, GasMode, Magnetization};
pub use output::{EventRecord, Injection, Sample, Trajectory};
pub use params::{BranchGroups, CoilBranch, Conditions, DimensionlessParams, Gas, PhysicalParams, ReleaseLaw, Scales};
pub use si::GasInjectorSi;

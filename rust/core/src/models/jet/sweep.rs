//! Parallel sweeps of jet-injector shots (rayon): many cases in one call, one `Result` per case
//! in input order, the same numbers whether run in parallel or serially (each case is an
//! independent deterministic run).

use super::drive::Drive;
use super::friction::FrictionModel;
use super::model::JetInjector;
use super::params::JetParams;
use super::shot::{simulate, ShotSummary, SimOptions};
use crate::error::SolveError;
use crate::solver::{Method, Options};
use rayon::prelude::*;

/// One case of a sweep.
#[derive(Clone, Debug)]
pub struct JetCase {
    pub params: JetParams,
    pub drive: Drive,
    pub friction: FrictionModel,
    pub t_end_s: f64,
    pub method: Method,
}

/// Run one case to its summary (no trajectories).
pub fn run_case(case: &JetCase, solver: &Options) -> Result<ShotSummary, SolveError> {
    let model = JetInjector::new(case.params, case.drive.clone(), case.friction)?;
    let mut opts = SimOptions::new(case.t_end_s, 1e-8).summary_only();
    opts.method = case.method;
    opts.solver = *solver;
    Ok(simulate(&model, &opts)?.summary)
}

/// Run every case; results in input order, one per case.
pub fn sweep(cases: &[JetCase], solver: &Options, parallel: bool) -> Vec<Result<ShotSummary, SolveError>> {
    if parallel {
        cases.par_iter().map(|c| run_case(c, solver)).collect()
    } else {
        cases.iter().map(|c| run_case(c, solver)).collect()
    }
}

/// Step responses over a grid of parameter sets x step voltages, parameter-major: result
/// `i * volts.len() + j` is parameter set `i` at voltage `volts[j]`. A bad voltage or parameter
/// set fails only its own items.
#[allow(clippy::too_many_arguments)]
pub fn sweep_step_voltages(
    param_sets: &[JetParams],
    volts: &[f64],
    duration_s: f64,
    t_end_s: f64,
    friction: FrictionModel,
    method: Method,
    solver: &Options,
    parallel: bool,
) -> Vec<Result<ShotSummary, SolveError>> {
    let items: Vec<(usize, usize)> =
        (0..param_sets.len()).flat_map(|i| (0..volts.len()).map(move |j| (i, j))).collect();
    let run = |&(i, j): &(usize, usize)| {
        let case =
            JetCase { params: param_sets[i], drive: Drive::step(volts[j], duration_s)?, friction, t_end_s, method };
        run_case(&case, solver)
    };
    if parallel {
        items.par_iter().map(run).collect()
    } else {
        items.iter().map(run).collect()
    }
}

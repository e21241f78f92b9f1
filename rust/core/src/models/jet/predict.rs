//! Predictions of measured jet-injector traces (issue 5): coil position, piston (tip) position
//! and jet speed at the sampled times, from the dense output (not the nearest step), with the
//! measured voltage trace or a step as the drive. Many parameter sets x experiments in one
//! parallel call ([`crate::sweep::grid`]).

use super::drive::Drive;
use super::friction::FrictionModel;
use super::model::{JetInjector, SharedExtra};
use super::params::JetParams;
use super::shot::{simulate, SimOptions};
use crate::error::SolveError;
use crate::solver::{Method, Options};
use crate::sweep::grid;

/// A measured quantity of a jet experiment (docs/measurements.md units).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JetQuantity {
    /// Coil displacement from its start [mm].
    CoilPosition,
    /// Piston-tip displacement from its start [mm].
    PistonPosition,
    /// Jet speed [m/s].
    JetSpeed,
}

impl JetQuantity {
    pub fn from_name(name: &str) -> Result<Self, SolveError> {
        match name {
            "coil_position" => Ok(JetQuantity::CoilPosition),
            "piston_position" => Ok(JetQuantity::PistonPosition),
            "jet_speed" => Ok(JetQuantity::JetSpeed),
            other => Err(SolveError::InvalidInput(format!(
                "unknown jet quantity {other:?}; allowed: coil_position, piston_position, jet_speed"
            ))),
        }
    }
}

/// One experiment: its drive and the observations to predict, (quantity, time [s]) in the
/// order the caller wants them back.
#[derive(Clone, Debug)]
pub struct JetExperiment {
    pub drive: Drive,
    pub observations: Vec<(JetQuantity, f64)>,
    pub t_end_s: f64,
}

/// Predict every observation of `exp` with `params`.
pub fn predict_experiment(
    params: &JetParams,
    exp: &JetExperiment,
    friction: FrictionModel,
    method: Method,
    extra: Option<&SharedExtra>,
) -> Result<Vec<f64>, SolveError> {
    let mut model = JetInjector::new(*params, exp.drive.clone(), friction)?;
    if let Some(x) = extra {
        model = model.with_extra(x.clone());
    }
    let mut times: Vec<f64> = exp.observations.iter().map(|o| o.1).collect();
    times.sort_by(|a, b| a.total_cmp(b));
    times.dedup();
    let mut opts = SimOptions::new(exp.t_end_s, 1e-8).summary_only();
    opts.method = method;
    opts.solver = Options::for_prediction(method);
    opts.sample_times_s = times.clone();
    let shot = simulate(&model, &opts)?;
    let s = shot.samples.ok_or_else(|| SolveError::InvalidInput("no samples were recorded".into()))?;
    exp.observations
        .iter()
        .map(|&(q, t)| {
            let k = times.partition_point(|&x| x < t);
            let v = match q {
                // Both positions are displacements from the start (docs/models/jet.md).
                JetQuantity::CoilPosition => 1e3 * s.coil_pos_m[k],
                JetQuantity::PistonPosition => 1e3 * s.tip_pos_m[k],
                JetQuantity::JetSpeed => s.jet_speed_m_s[k],
            };
            Ok(v)
        })
        .collect()
}

/// Predict every experiment for every parameter set, in parallel; item `i * n_exp + j`.
pub fn predict_grid(
    param_sets: &[JetParams],
    experiments: &[JetExperiment],
    friction: FrictionModel,
    method: Method,
    extra: &[Option<SharedExtra>],
    parallel: bool,
) -> Vec<Result<Vec<f64>, SolveError>> {
    let idx: Vec<usize> = (0..param_sets.len()).collect();
    grid(&idx, experiments, parallel, |&i, e| predict_experiment(&param_sets[i], e, friction, method, extra.get(i).and_then(|x| x.as_ref())))
}

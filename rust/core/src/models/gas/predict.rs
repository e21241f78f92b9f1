//! Predictions of measured gas-injector data (issue 5): chart masses for
//! (pressure, injection time, supply voltage, temperature) experiments, and current and
//! needle-lift traces at the sampled times from the dense output (not the nearest step).
//! Many parameter sets x condition groups in one parallel call ([`crate::sweep::grid`]).

use super::chart::{chart, simulate, RunConfig};
use super::effects::GasEffects;
use super::extra::GasExtraTerms;
use super::model::GasInjector;
use super::params::DimensionlessParams;
use crate::error::SolveError;
use crate::sweep::grid;
use std::sync::Arc;

/// A traced quantity of a gas experiment (docs/measurements.md units).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GasTrace {
    /// Coil current [A].
    Current,
    /// Needle lift [mm].
    NeedleLift,
}

impl GasTrace {
    pub fn from_name(name: &str) -> Result<Self, SolveError> {
        match name {
            "current" => Ok(GasTrace::Current),
            "needle_lift" => Ok(GasTrace::NeedleLift),
            other => Err(SolveError::InvalidInput(format!("unknown gas trace {other:?}; allowed: current, needle_lift"))),
        }
    }
}

/// Experiments that share operating conditions: one chart over `pulses_ms` plus traces.
#[derive(Clone, Debug)]
pub struct GasGroup {
    /// Rail pressure [Pa, absolute].
    pub pressure_pa: f64,
    pub supply_voltage_v: f64,
    pub temperature_k: f64,
    /// Pulse lengths whose injected mass is observed [ms].
    pub pulses_ms: Vec<f64>,
    /// Traced injections: pulse length [ms] and the (quantity, time [ms]) observations.
    pub traces: Vec<(f64, Vec<(GasTrace, f64)>)>,
}

/// A parameter set with its effects and optional user terms.
#[derive(Clone)]
pub struct GasModelSpec {
    pub params: DimensionlessParams,
    pub effects: GasEffects,
    pub extra: Option<Arc<dyn GasExtraTerms + Send + Sync>>,
}

/// The model of `spec` at the group's operating conditions: another supply voltage goes through
/// the physical form (the physics stays, the groups change); the temperature only scales the
/// mass flow (eq. 15).
pub fn model_for(spec: &GasModelSpec, g: &GasGroup) -> Result<GasInjector, SolveError> {
    let mut params = spec.params;
    if g.supply_voltage_v != params.conditions.supply_voltage {
        params = params.at_supply_voltage(g.supply_voltage_v)?;
    }
    params.conditions.temperature = g.temperature_k;
    let model = GasInjector::new(&params, &spec.effects, g.pressure_pa)?;
    Ok(match &spec.extra {
        Some(x) => model.with_extra(x.clone()),
        None => model,
    })
}

/// Predictions of one group: the masses [mg] in `pulses_ms` order, then every trace's values
/// in its given order.
/// `parallel_chart`: run the chart's closing phases in parallel too (when the grid has fewer
/// items than threads; the result is the same bit for bit).
pub fn predict_group(spec: &GasModelSpec, g: &GasGroup, cfg: &RunConfig, parallel_chart: bool) -> Result<Vec<f64>, SolveError> {
    let model = model_for(spec, g)?;
    let mut out = if g.pulses_ms.is_empty() { Vec::new() } else { chart(&model, &g.pulses_ms, cfg, parallel_chart)? };
    for (pulse_ms, obs) in &g.traces {
        let times: Vec<f64> = obs.iter().map(|o| o.1).collect();
        let inj = simulate(&model, *pulse_ms, &times, cfg)?;
        // `samples` come back sorted by time; map each observation to its sorted position.
        let mut order: Vec<usize> = (0..times.len()).collect();
        order.sort_by(|&a, &b| times[a].total_cmp(&times[b]));
        let mut rank = vec![0usize; times.len()];
        for (r, &i) in order.iter().enumerate() {
            rank[i] = r;
        }
        for (i, (q, _)) in obs.iter().enumerate() {
            let k = rank[i];
            out.push(match q {
                GasTrace::Current => inj.samples.current_a[k],
                GasTrace::NeedleLift => inj.samples.lift_mm[k],
            });
        }
    }
    Ok(out)
}

/// Every group for every model spec, in parallel; item `i * groups.len() + j`.
pub fn predict_grid(specs: &[GasModelSpec], groups: &[GasGroup], cfg: &RunConfig, parallel: bool) -> Vec<Result<Vec<f64>, SolveError>> {
    let inner = parallel && specs.len() * groups.len() < rayon::current_num_threads();
    grid(specs, groups, parallel, |s, g| predict_group(s, g, cfg, inner))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> GasModelSpec {
        GasModelSpec { params: DimensionlessParams::paper(), effects: GasEffects::default(), extra: None }
    }

    #[test]
    fn group_predictions_match_chart_and_simulate_and_parallel_equals_serial() {
        let cfg = RunConfig::default();
        let g = GasGroup {
            pressure_pa: 9e5,
            supply_voltage_v: 13.0,
            temperature_k: 293.0,
            pulses_ms: vec![2.0, 5.0, 1.5],
            traces: vec![(2.0, vec![(GasTrace::Current, 1.5), (GasTrace::NeedleLift, 1.8), (GasTrace::Current, 0.5)])],
        };
        let out = predict_group(&paper(), &g, &cfg, false).unwrap();
        let model = model_for(&paper(), &g).unwrap();
        let masses = chart(&model, &[2.0, 5.0, 1.5], &cfg, false).unwrap();
        assert_eq!(&out[..3], &masses[..]);
        let inj = simulate(&model, 2.0, &[0.5, 1.5, 1.8], &cfg).unwrap();
        assert_eq!(out[3], inj.samples.current_a[1]);
        assert_eq!(out[4], inj.samples.lift_mm[2]);
        assert_eq!(out[5], inj.samples.current_a[0]);
        let specs = vec![paper(), paper()];
        let groups = vec![g.clone(), GasGroup { pressure_pa: 8e5, ..g }];
        let s = predict_grid(&specs, &groups, &cfg, false);
        let p = predict_grid(&specs, &groups, &cfg, true);
        for (a, b) in s.iter().zip(&p) {
            assert_eq!(a.as_ref().unwrap(), b.as_ref().unwrap());
        }
    }

    #[test]
    fn masses_scale_as_one_over_sqrt_temperature_and_voltage_goes_through_the_physics() {
        let cfg = RunConfig::default();
        let g = |t: f64, v: f64| GasGroup { pressure_pa: 9e5, supply_voltage_v: v, temperature_k: t, pulses_ms: vec![5.0], traces: vec![] };
        let m293 = predict_group(&paper(), &g(293.0, 13.0), &cfg, true).unwrap()[0];
        let m330 = predict_group(&paper(), &g(330.0, 13.0), &cfg, false).unwrap()[0];
        assert!((m330 / m293 - (293.0f64 / 330.0).sqrt()).abs() < 1e-12);
        // A lower supply voltage opens later: less mass.
        let m11 = predict_group(&paper(), &g(293.0, 11.0), &cfg, false).unwrap()[0];
        assert!(m11 < m293, "{m11} vs {m293}");
    }
}

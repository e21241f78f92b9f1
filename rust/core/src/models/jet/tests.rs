//! Integration tests of the jet injector: paper reproduction, closed-form steady state, energy
//! and volume balances, invariants, friction laws, effects, user terms, sweeps.

use super::*;
use crate::solver::{Method, Options};
use std::sync::Arc;

fn model(params: JetParams, drive: Drive, friction: FrictionModel) -> JetInjector {
    JetInjector::new(params, drive, friction).expect("valid test model")
}

fn step(volts: f64, duration_ms: f64) -> Drive {
    Drive::step(volts, duration_ms * 1e-3).expect("valid step")
}

fn run(m: &JetInjector, t_end_ms: f64, rtol: f64) -> JetShot {
    simulate(m, &SimOptions::new(t_end_ms * 1e-3, rtol)).expect("run succeeds")
}

fn sampled(m: &JetInjector, times_ms: &[f64], t_end_ms: f64, rtol: f64) -> Trajectory {
    let mut o = SimOptions::new(t_end_ms * 1e-3, rtol);
    o.record_steps = false;
    o.sample_times_s = times_ms.iter().map(|t| t * 1e-3).collect();
    simulate(m, &o).expect("run succeeds").samples.expect("samples requested")
}

fn grid(a_ms: f64, b_ms: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| a_ms + (b_ms - a_ms) * i as f64 / (n - 1) as f64).collect()
}

/// docs/models/jet.md's independent check: 304 V / 25 ms -> 180.0 m/s steady (mean over the
/// last third of the pulse), ~206 m/s peak at ~4 ms, ~36 A peak current, ~13 mm stroke.
#[test]
fn paper_step_response_is_reproduced() {
    for fr in [FrictionModel::Regularized, FrictionModel::StickSlip] {
        let shot = run(&model(JetParams::default(), step(304.0, 25.0), fr), 35.0, 1e-8);
        let s = shot.summary;
        let steady = s.steady_jet_speed_m_s.expect("a pulse");
        assert!((steady - 180.0).abs() < 1.0, "{fr:?}: steady {steady}");
        assert!((s.peak_jet_speed_m_s - 206.0).abs() < 2.0, "{fr:?}: peak {}", s.peak_jet_speed_m_s);
        assert!((3.0e-3..5.0e-3).contains(&s.time_of_peak_jet_s), "{fr:?}: peak at {}", s.time_of_peak_jet_s);
        assert!((s.peak_current_a - 36.0).abs() < 1.0, "{fr:?}: current {}", s.peak_current_a);
        let stroke = s.tip_advance_at_pulse_end_m.expect("pulse end reached");
        assert!((stroke - 0.013).abs() < 0.001, "{fr:?}: stroke {stroke}");
        let first = s.time_to_first_jet_s.expect("a jet");
        assert!(first > 0.0 && first < 1e-3, "{fr:?}: first jet {first}");
        // After the pulse the coil pulls the tip back and the jet stops (spec).
        assert!(shot.final_state.pressure_pa == 0.0, "{fr:?}: P at end {}", shot.final_state.pressure_pa);
        assert!(s.max_tip_advance_m - shot.final_state.tip_pos_m > 1e-3, "{fr:?}: no pull-back");
        assert!(!shot.stopped_early);
    }
}

/// The long-pulse mean jet speed approaches the closed-form steady state.
#[test]
fn steady_jet_speed_matches_closed_form() {
    for volts in [150.0, 304.0] {
        let p = JetParams::default();
        let closed = steady_state(&p, volts).unwrap();
        let shot = run(&model(p, step(volts, 30.0), FrictionModel::Regularized), 30.0, 1e-9);
        let steady = shot.summary.steady_jet_speed_m_s.unwrap();
        assert!(
            (steady - closed.jet_speed_m_s).abs() < 2e-3 * closed.jet_speed_m_s,
            "{volts} V: simulated {steady} vs closed form {}",
            closed.jet_speed_m_s
        );
        let tr = shot.steps.unwrap();
        let i_end = *tr.current_a.last().unwrap();
        assert!((i_end - closed.current_a).abs() < 0.01 * closed.current_a, "{i_end} vs {}", closed.current_a);
    }
}

fn residual_ratio(m: &JetInjector, t_end_ms: f64, rtol: f64) -> (f64, EnergyBudget) {
    let mut o = SimOptions::new(t_end_ms * 1e-3, rtol).summary_only();
    o.energy_audit = true;
    let e = simulate(m, &o).unwrap().energy.unwrap();
    ((e.residual / e.electrical_input).abs(), e)
}

/// Electrical energy in = losses + stored + jet outflow; the residual shrinks with the tolerance.
#[test]
fn energy_balance_closes_and_converges() {
    let effects_on = JetParams {
        semi_inductance_K: 0.05,
        tip_cubic_stiffness: 2e9,
        bl_curvature: 0.01,
        discharge_loss: 0.1,
        orifice_compliance: 0.01,
        tau_eddy_ms: 0.2,
        ..JetParams::default()
    };
    for (params, fr) in [
        (JetParams::default(), FrictionModel::Regularized),
        (JetParams::default(), FrictionModel::RegularizedFull),
        (stiff_band_params(), FrictionModel::Regularized),
        (JetParams::default(), FrictionModel::StickSlip),
        (effects_on, FrictionModel::Regularized),
        (effects_on, FrictionModel::StickSlip),
    ] {
        let m = model(params, step(304.0, 25.0), fr);
        let (coarse, _) = residual_ratio(&m, 32.0, 1e-4);
        let (fine, e) = residual_ratio(&m, 32.0, 1e-9);
        assert!(fine < 1e-9, "{fr:?}: relative residual {fine:e} at rtol 1e-9 ({e:?})");
        assert!(fine < 1e-2 * coarse, "{fr:?}: residual does not shrink: {coarse:e} -> {fine:e}");
        // Every sink is a sink.
        for loss in [e.resistive_loss, e.coil_damping_loss, e.piston_damping_loss, e.friction_loss, e.jet_outflow] {
            assert!(loss >= 0.0, "{e:?}");
        }
        assert!(e.jet_outflow > 1.0 && e.jet_kinetic_flux > e.jet_outflow, "{e:?}");
        // The creep inertia (energy.rs) is there exactly when the tip creeps, and tiny.
        assert_eq!(e.creep_inertia == 0.0, fr != FrictionModel::Regularized, "{fr:?}: {e:?}");
        assert!(e.creep_inertia.abs() < 1e-6 * e.electrical_input, "{e:?}");
        if params.tau_eddy_ms > 0.0 {
            assert!(e.eddy_lag_work != 0.0 && e.semi_inductance_loss > 0.0);
        } else {
            assert_eq!((e.eddy_lag_work, e.semi_inductance_loss), (0.0, 0.0));
        }
    }
}

/// Eq. 7 conserves the reference-density fluid volume: A_p y2 = V_del + V_f P / B_af - V_refill
/// with V_f = A_p (L_f - y2) the current column (exact for eq. 7, see energy.rs).
#[test]
fn volume_balance_holds_along_the_shot() {
    for fr in [FrictionModel::Regularized, FrictionModel::StickSlip] {
        let p = JetParams { discharge_loss: 0.05, ..JetParams::default() };
        let m = model(p, step(304.0, 25.0), fr);
        let shot = run(&m, 35.0, 1e-9);
        let tr = shot.steps.as_ref().unwrap();
        let scale = p.piston_area_m2 * shot.summary.max_tip_advance_m;
        let balance = |i: usize| {
            let v_f = p.piston_area_m2 * (p.fluid_length_m - tr.tip_pos_m[i]);
            p.piston_area_m2 * tr.tip_pos_m[i] - tr.delivered_m3[i] - v_f * tr.pressure_pa[i] / p.bulk_modulus_Pa
        };
        // While the tip advances (the pulse) nothing refills: the balance is pointwise.
        let mut worst: f64 = 0.0;
        for i in 0..tr.len() {
            if tr.t_s[i] <= 0.025 {
                worst = worst.max(balance(i).abs());
            }
        }
        assert!(worst < 1e-7 * scale, "{fr:?}: pulse volume error {worst:e} of {scale:e}");
        let end = balance(tr.len() - 1) + shot.summary.refill_volume_m3;
        assert!(
            end.abs() < 1e-6 * scale,
            "{fr:?}: end volume error {end:e} (refill {:e})",
            shot.summary.refill_volume_m3
        );
        assert!(shot.summary.refill_volume_m3 > 1e-9, "the tip retracts at P = 0 after the pulse");
    }
}

#[test]
fn invariants_hold_on_every_step_and_sample() {
    let traces = [
        Drive::step(304.0, 0.025).unwrap(),
        // A pulse with a reversed tail: the tip is pulled back hard.
        Drive::samples(&[0.0, 0.004, 0.012, 0.014, 0.02], &[0.0, 250.0, 250.0, -200.0, 0.0]).unwrap(),
    ];
    for drive in traces {
        for fr in [FrictionModel::Regularized, FrictionModel::StickSlip] {
            let m = model(JetParams::default(), drive.clone(), fr);
            let mut o = SimOptions::new(0.03, 1e-7);
            o.sample_times_s = grid(0.0, 30.0, 601).iter().map(|t| t * 1e-3).collect();
            let shot = simulate(&m, &o).unwrap();
            // The raw state at every step end and after every reset: P >= 0, volume monotone.
            let mut sys = m.clone();
            let y0 = sys.start(0.0);
            let mut rec = crate::hybrid::record::Recorder::<JET_N>::new(true, Vec::new());
            crate::solver::integrate(&mut sys, 0.0, y0, 0.03, o.method, &o.solver, &mut rec).unwrap();
            assert!(rec.y.iter().all(|y| y[state::PRESSURE] >= 0.0), "{fr:?}: negative pressure at a step end");
            assert!(rec.y.windows(2).all(|w| w[1][state::DELIVERED] >= w[0][state::DELIVERED]));
            for tr in [shot.steps.as_ref().unwrap(), shot.samples.as_ref().unwrap()] {
                for (name, col) in tr.columns() {
                    assert!(col.iter().all(|v| v.is_finite()), "{name} has a non-finite value");
                }
                assert!(tr.pressure_pa.iter().all(|&p| p >= 0.0), "negative pressure reported");
                assert!(tr.delivered_m3.windows(2).all(|w| w[1] >= w[0]), "delivered volume decreased");
                assert!(tr.jet_speed_m_s.iter().all(|&v| v >= 0.0));
            }
        }
    }
}

/// The reported delivered volume never decreases, to the end of the run: the integrated state
/// may fall by its local error after a step (stick-slip, 30-60 ms: ~1e-12 uL), the steps, the
/// dense samples and the summary report its running maximum (shot::monotone_volume).
#[test]
fn delivered_volume_never_decreases_to_the_end_of_the_run() {
    let tough = JetParams { breakaway_ratio: 1.6, preload_force_N: 8.0, ..JetParams::default() };
    for params in [JetParams::default(), tough] {
        for fr in [FrictionModel::Regularized, FrictionModel::StickSlip] {
            let mut o = SimOptions::new(0.06, 1e-8);
            o.sample_times_s = grid(0.0, 60.0, 3001).iter().map(|t| t * 1e-3).collect();
            let shot = simulate(&model(params, step(304.0, 25.0), fr), &o).unwrap();
            let steps = shot.steps.as_ref().unwrap();
            for tr in [steps, shot.samples.as_ref().unwrap()] {
                assert!(tr.delivered_m3.windows(2).all(|w| w[1] >= w[0]), "{fr:?}: delivered volume decreased");
            }
            let last = *steps.delivered_m3.last().unwrap();
            assert_eq!(shot.summary.delivered_volume_m3, last, "{fr:?}: the summary is the last reported volume");
            assert!((last - shot.final_state.delivered_m3).abs() < 1e-9 * last, "{fr:?}: within the integration error");
        }
    }
    assert_eq!(shot::monotone_volume(Some(2.0), 1.0), 2.0);
    assert_eq!(shot::monotone_volume(None, 1.0), 1.0);
}

/// A lag shorter than effects::EDDY_STATE_MIN_TAU_MS runs on its slow manifold: as fast as no
/// lag (1e-70 ms took 1e7 steps as a state), equal to no lag in the limit, continuous with the
/// lag as a state at the threshold, and the energy balance still closes.
#[test]
fn a_tiny_eddy_lag_is_fast_and_continuous_with_the_lag_state() {
    let run_with = |tau_ms: f64| {
        let p = JetParams { tau_eddy_ms: tau_ms, ..JetParams::default() };
        let mut o = SimOptions::new(0.035, 1e-9);
        o.energy_audit = true;
        simulate(&model(p, step(304.0, 25.0), FrictionModel::Regularized), &o).unwrap()
    };
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let none = run_with(0.0);
    let tiny = run_with(1e-70);
    assert!(tiny.stats.n_steps <= none.stats.n_steps + 10, "{} steps", tiny.stats.n_steps);
    assert!(rel(tiny.summary.delivered_volume_m3, none.summary.delivered_volume_m3) < 1e-12);
    let threshold = effects::EDDY_STATE_MIN_TAU_MS;
    let (below, above) = (run_with(threshold * (1.0 - 1e-9)), run_with(threshold));
    for (a, b) in [
        (below.summary.steady_jet_speed_m_s.unwrap(), above.summary.steady_jet_speed_m_s.unwrap()),
        (below.summary.peak_jet_speed_m_s, above.summary.peak_jet_speed_m_s),
        (below.summary.delivered_volume_m3, above.summary.delivered_volume_m3),
        (below.summary.max_tip_advance_m, above.summary.max_tip_advance_m),
    ] {
        assert!(rel(a, b) < 1e-5, "{a} vs {b}");
    }
    for shot in [&tiny, &below] {
        let e = shot.energy.unwrap();
        assert!(e.residual.abs() < 1e-9 * e.electrical_input, "{e:?}");
    }
}

#[test]
fn zero_voltage_moves_nothing() {
    for fr in [FrictionModel::Regularized, FrictionModel::StickSlip] {
        let shot = run(&model(JetParams::default(), Drive::zero(), fr), 20.0, 1e-8);
        assert_eq!(shot.final_state, JetVars::default(), "{fr:?}");
        assert_eq!(shot.summary.steady_jet_speed_m_s, None);
        assert_eq!(shot.summary.time_to_first_jet_s, None);
        assert_eq!(shot.summary.peak_jet_speed_m_s, 0.0);
    }
}

/// Away from zero tip speed both friction laws are the same eq. 3, so the shots agree there.
/// Measured (rtol 1e-9, 2-25 ms): |d v_jet| <= 0.03 m/s, |d y2| <= 2 um (the regularised tip
/// creeps before breakaway, so it starts ~0.13 ms earlier; this offset is all the difference).
#[test]
fn regularized_and_stick_slip_agree_away_from_zero_speed() {
    let times = grid(2.0, 25.0, 231);
    let reg = sampled(&model(JetParams::default(), step(304.0, 25.0), FrictionModel::Regularized), &times, 25.0, 1e-9);
    let ss = sampled(&model(JetParams::default(), step(304.0, 25.0), FrictionModel::StickSlip), &times, 25.0, 1e-9);
    let max_diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let dv = max_diff(&reg.jet_speed_m_s, &ss.jet_speed_m_s);
    let dy = max_diff(&reg.tip_pos_m, &ss.tip_pos_m);
    eprintln!("regularized vs stick-slip, 2-25 ms: max |d v_jet| = {dv:.4} m/s, max |d y2| = {:.3} um", dy * 1e6);
    assert!(dv < 0.1, "jet speeds differ by {dv} m/s");
    assert!(dy < 5e-6, "tip positions differ by {dy} m");
    assert!(dv > 0.0, "the two laws are different code paths");
}

/// spec: C_BF above ~1.17 turns steady sliding into a stick-slip limit cycle (the jet swings
/// ~+-16 m/s around ~176 m/s at C_BF = 1.5); at the default 1.1 the jet settles.
#[test]
fn strong_stribeck_hump_gives_a_limit_cycle() {
    let times = grid(17.0, 25.0, 801);
    let swing = |cbf: f64| {
        let p = JetParams { breakaway_ratio: cbf, ..JetParams::default() };
        let tr = sampled(&model(p, step(304.0, 25.0), FrictionModel::StickSlip), &times, 25.0, 1e-8);
        let max = tr.jet_speed_m_s.iter().cloned().fold(f64::MIN, f64::max);
        let min = tr.jet_speed_m_s.iter().cloned().fold(f64::MAX, f64::min);
        let mean = tr.jet_speed_m_s.iter().sum::<f64>() / tr.len() as f64;
        (max - min, mean)
    };
    // At 1.1 the start-up oscillation is still decaying (+-2 m/s by 17 ms); at 1.5 the swing is
    // sustained and an order larger.
    let (calm, _) = swing(1.1);
    let (cycle, mean) = swing(1.5);
    assert!(calm < 5.0, "C_BF 1.1: swing {calm}");
    assert!(cycle > 20.0 && cycle < 50.0, "C_BF 1.5: swing {cycle}");
    assert!((mean - 176.0).abs() < 5.0, "C_BF 1.5: mean {mean}");
}

/// A sampled trace equal to the step gives the same shot; its breakpoints are hit exactly.
#[test]
fn sampled_waveform_matches_the_step() {
    let p = JetParams::default();
    let trace = Drive::samples(&[0.0, 0.010, 0.025, 0.025 + 1e-9], &[304.0, 304.0, 304.0, 0.0]).unwrap();
    let a = run(&model(p, step(304.0, 25.0), FrictionModel::Regularized), 30.0, 1e-9).summary;
    let shot = run(&model(p, trace, FrictionModel::Regularized), 30.0, 1e-9);
    let b = shot.summary;
    assert!((a.peak_jet_speed_m_s - b.peak_jet_speed_m_s).abs() < 1e-5);
    assert!((a.steady_jet_speed_m_s.unwrap() - b.steady_jet_speed_m_s.unwrap()).abs() < 1e-5);
    assert!((a.delivered_volume_m3 - b.delivered_volume_m3).abs() < 1e-4 * a.delivered_volume_m3);
    let bp: Vec<f64> = shot.events.iter().filter(|e| e.label == "voltage_breakpoint").map(|e| e.t_s).collect();
    assert_eq!(bp, vec![0.010, 0.025, 0.025 + 1e-9]);
}

/// Dense samples come from the step interpolants: at the recorded step times they reproduce
/// the steps, and between steps they match a much tighter run.
#[test]
fn dense_samples_are_interpolants() {
    let m = model(JetParams::default(), step(304.0, 25.0), FrictionModel::Regularized);
    let steps = run(&m, 20.0, 1e-8).steps.unwrap();
    let picks: Vec<f64> = steps.t_s.iter().step_by(7).map(|t| t * 1e3).collect();
    let at_steps = sampled(&m, &picks, 20.0, 1e-8);
    for (k, i) in (0..steps.len()).step_by(7).enumerate() {
        assert!((at_steps.tip_pos_m[k] - steps.tip_pos_m[i]).abs() <= 1e-12, "at {}", steps.t_s[i]);
    }
    let between = grid(0.5, 19.5, 97);
    let loose = sampled(&m, &between, 20.0, 1e-8);
    let tight = sampled(&m, &between, 20.0, 1e-11);
    for (i, t) in between.iter().enumerate() {
        assert!((loose.jet_speed_m_s[i] - tight.jet_speed_m_s[i]).abs() < 1e-3, "at {t} ms");
    }
}

/// Every effect is off at its null value and smooth there: the finite-difference slope of the
/// prediction settles as the step shrinks (a score test can see it).
#[test]
fn effects_are_differentiable_at_null() {
    let times = [2.0, 4.0, 10.0, 20.0];
    let predict = |p: JetParams| {
        let tr = sampled(&model(p, step(304.0, 25.0), FrictionModel::Regularized), &times, 20.0, 1e-11);
        let mut out = tr.jet_speed_m_s.clone();
        out.extend(tr.current_a.iter());
        out.extend(tr.tip_pos_m.iter().map(|y| y * 1e4));
        out
    };
    let base = predict(JetParams::default());
    for (name, eps) in [
        ("semi_inductance_K", 2e-3),
        ("tip_cubic_stiffness", 2e8),
        ("bl_curvature", 1e-3),
        ("bl_curvature", -1e-3),
        ("discharge_loss", 4e-3),
        ("orifice_compliance", 1e-3),
        ("tau_eddy_ms", 4e-3),
    ] {
        let slope = |h: f64| {
            let y = predict(JetParams::default().with(name, h).unwrap());
            y.iter().zip(&base).map(|(a, b)| (a - b) / h).collect::<Vec<f64>>()
        };
        let (s1, s2) = (slope(eps), slope(eps / 2.0));
        let norm = s2.iter().map(|v| v * v).sum::<f64>().sqrt();
        let diff = s1.iter().zip(&s2).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        assert!(norm > 0.0, "{name}: no effect at all");
        assert!(diff < 0.05 * norm, "{name}: slope not settled ({diff:e} vs {norm:e})");
    }
}

struct FlowFactor(f64);
impl JetExtraTerms for FlowFactor {
    fn terms(&self, _t: f64, _x: &JetVars, _v: f64) -> ExtraTerms {
        ExtraTerms { flow_area_factor: self.0, ..ExtraTerms::default() }
    }
    fn acts_on_piston(&self) -> bool {
        false
    }
}

struct ExtraVolts(f64);
impl JetExtraTerms for ExtraVolts {
    fn terms(&self, _t: f64, _x: &JetVars, v: f64) -> ExtraTerms {
        // Only while the drive is on, so that it is the same as a higher step.
        ExtraTerms { coil_voltage_v: if v != 0.0 { self.0 } else { 0.0 }, ..ExtraTerms::default() }
    }
    fn acts_on_piston(&self) -> bool {
        false
    }
}

/// The user-term hook enters the slots it names: a flow-area factor equals the discharge loss,
/// an extra coil voltage equals a higher drive; the energy audit counts the extra work.
#[test]
fn user_terms_enter_their_slots() {
    let p = JetParams::default();
    let times = grid(1.0, 24.0, 47);
    let builtin = sampled(
        &model(JetParams { discharge_loss: 0.2, ..p }, step(304.0, 25.0), FrictionModel::Regularized),
        &times,
        25.0,
        1e-9,
    );
    let hooked = model(p, step(304.0, 25.0), FrictionModel::Regularized).with_extra(Arc::new(FlowFactor(0.8)));
    let user = sampled(&hooked, &times, 25.0, 1e-9);
    for i in 0..times.len() {
        assert!((builtin.pressure_pa[i] - user.pressure_pa[i]).abs() < 1e-6 * builtin.pressure_pa[i].max(1.0));
    }
    let higher = sampled(&model(p, step(314.0, 25.0), FrictionModel::Regularized), &times, 25.0, 1e-9);
    let boosted_model = model(p, step(304.0, 25.0), FrictionModel::Regularized).with_extra(Arc::new(ExtraVolts(10.0)));
    let boosted = sampled(&boosted_model, &times, 25.0, 1e-9);
    for i in 0..times.len() {
        assert!((higher.jet_speed_m_s[i] - boosted.jet_speed_m_s[i]).abs() < 1e-6);
    }
    let (ratio, e) = residual_ratio(&boosted_model, 30.0, 1e-9);
    assert!(e.extra_input > 0.0 && ratio < 1e-9, "{e:?}");
}

#[test]
fn an_emptied_ampoule_stops_the_run() {
    let m = model(JetParams::default(), step(304.0, 200.0), FrictionModel::Regularized);
    let mut o = SimOptions::new(0.2, 1e-8);
    o.sample_times_s = vec![0.01, 0.19];
    let shot = simulate(&m, &o).unwrap();
    assert!(shot.stopped_early);
    assert_eq!(shot.events.last().map(|e| e.label), Some("ampoule_empty"));
    let lf = JetParams::default().fluid_length_m;
    assert!((shot.final_state.tip_pos_m - 0.99 * lf).abs() < 1e-9);
    let s = shot.samples.unwrap();
    assert!(s.jet_speed_m_s[0].is_finite() && s.jet_speed_m_s[1].is_nan());
}

#[test]
fn bad_run_options_are_invalid_input() {
    let m = JetInjector::paper_default().unwrap();
    let bad = [
        SimOptions { t_end_s: -1.0, ..SimOptions::new(0.01, 1e-8) },
        SimOptions { t_end_s: f64::NAN, ..SimOptions::new(0.01, 1e-8) },
        SimOptions { sample_times_s: vec![0.002, 0.001], ..SimOptions::new(0.01, 1e-8) },
        SimOptions { sample_times_s: vec![0.02], ..SimOptions::new(0.01, 1e-8) },
        SimOptions { method: Method::Dopri5 { rtol: -1.0, atol: 1e-9 }, ..SimOptions::new(0.01, 1e-8) },
        SimOptions { first_jet_threshold_m_s: 0.0, ..SimOptions::new(0.01, 1e-8) },
    ];
    for o in bad {
        assert!(matches!(simulate(&m, &o), Err(crate::SolveError::InvalidInput(_))), "{o:?}");
    }
}

#[test]
fn fixed_step_methods_agree_with_dopri5() {
    let m = model(JetParams::default(), step(304.0, 10.0), FrictionModel::Regularized);
    let reference = run(&m, 10.0, 1e-10).summary;
    let mut o = SimOptions::new(0.010, 1e-8).summary_only();
    o.method = Method::Rk4 { dt: 2e-7 };
    let rk4 = simulate(&m, &o).unwrap().summary;
    assert!((rk4.peak_jet_speed_m_s - reference.peak_jet_speed_m_s).abs() < 0.05, "{rk4:?}");
    assert!((rk4.delivered_volume_m3 / reference.delivered_volume_m3 - 1.0).abs() < 1e-3);
}

#[test]
fn sweeps_are_ordered_parallel_equals_serial_and_fail_per_item() {
    let volts: Vec<f64> = vec![50.0, 100.0, 150.0, 200.0, 250.0, 304.0, 350.0, 2.0e4];
    let sets =
        [JetParams::default(), JetParams { breakaway_ratio: 1.05, tip_stiffness_N_m: 8e4, ..JetParams::default() }];
    let method = Method::Dopri5 { rtol: 1e-7, atol: 1e-10 };
    let opts = Options::default();
    let par = sweep_step_voltages(&sets, &volts, 0.012, 0.015, FrictionModel::Regularized, method, &opts, true);
    let ser = sweep_step_voltages(&sets, &volts, 0.012, 0.015, FrictionModel::Regularized, method, &opts, false);
    assert_eq!(par.len(), sets.len() * volts.len());
    assert_eq!(par, ser, "parallel and serial differ");
    for (k, r) in par.iter().enumerate() {
        let v = volts[k % volts.len()];
        if v > 1e4 {
            assert!(matches!(r, Err(crate::SolveError::InvalidInput(_))), "{v} V should fail");
        } else {
            assert!(r.is_ok(), "{v} V: {r:?}");
        }
    }
    // In order: peak jet speed grows with voltage within each parameter set.
    for i in 0..sets.len() {
        let peaks: Vec<f64> =
            (0..volts.len() - 1).map(|j| par[i * volts.len() + j].as_ref().unwrap().peak_jet_speed_m_s).collect();
        assert!(peaks.windows(2).all(|w| w[1] > w[0]), "{peaks:?}");
    }
    // A generic case list, including an invalid parameter set, in one call.
    let bad = JetParams { coil_mass_kg: -1.0, ..JetParams::default() };
    let cases: Vec<JetCase> = [JetParams::default(), bad]
        .iter()
        .map(|&params| JetCase {
            params,
            drive: step(304.0, 5.0),
            friction: FrictionModel::StickSlip,
            t_end_s: 0.005,
            method,
        })
        .collect();
    let out = sweep(&cases, &opts, true);
    assert!(out[0].is_ok() && matches!(&out[1], Err(crate::SolveError::InvalidInput(m)) if m.contains("coil_mass_kg")));
}

/// The friction set of docs/numerics.md "Stiffness" that diagnosis fits wander into: a stiff
/// band (m_p / c = 1e-6 s at P = 0) and a Stribeck stick-slip cycle through the pulse.
fn stiff_band_params() -> JetParams {
    JetParams {
        preload_force_N: 18.0,
        coulomb_pressure_coeff_m2: 5.6e-6,
        viscous_friction_N_s_m: 3.2,
        stribeck_coeff_s_m: 2.0,
        ..JetParams::default()
    }
}

/// The band's time constant m_p / c at P = 0, the largest it takes in a run (creep.rs).
fn band_time_constant_at_rest(p: &JetParams) -> f64 {
    p.piston_mass_kg / (p.piston_damping_N_s_m + friction::band_slope(p, friction::coulomb_force(p, 0.0)))
}

/// creep.rs: the reduction's position error is O(v_e m_p / c). A creeping case (18 N preload,
/// 100 V for 5 ms: breakaway, sliding, deceleration into the band, creep back under the tip
/// spring) against the full band, both at rtol 1e-11: within 3 v_e tau_b (the skipped entry
/// transient, v_e tau_b, plus the O(tau_b) lag of the creeping motion), and shrinking in
/// proportion when tau_b does (a 4 times lighter piston; measured ratio 0.19).
#[test]
fn creep_matches_the_full_band_within_its_time_constant() {
    let times = grid(0.0, 30.0, 601);
    let mut diffs = Vec::new();
    for mass in [2e-3, 5e-4] {
        let p = JetParams { piston_mass_kg: mass, ..stiff_band_params() };
        let tau = band_time_constant_at_rest(&p);
        assert!(tau < creep::CREEP_TIME_CONSTANT_S, "a stiff band: tau_b {tau}");
        let reduced = model(p, step(100.0, 5.0), FrictionModel::Regularized);
        let shot = run(&reduced, 30.0, 1e-8);
        let entries = shot.events.iter().filter(|e| e.label == model::CREEP_ENTER).count();
        assert!(entries >= 1, "the case creeps: {:?}", shot.events);
        let a = sampled(&reduced, &times, 30.0, 1e-11);
        let b = sampled(&model(p, step(100.0, 5.0), FrictionModel::RegularizedFull), &times, 30.0, 1e-11);
        let diff = a.tip_pos_m.iter().zip(&b.tip_pos_m).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        let bound = 3.0 * p.regularization_speed_m_s * tau;
        assert!(diff < bound, "m_p {mass}: position difference {diff:e} m over 3 v_e tau_b = {bound:e} m");
        assert!(diff > 1e-3 * bound, "m_p {mass}: the reduction should be visible above rtol 1e-11: {diff:e}");
        diffs.push(diff);
    }
    assert!(diffs[1] < 0.35 * diffs[0], "error does not shrink with tau_b: {diffs:?}");
}

/// The creep mode's switches sit where creep.rs puts them: every `creep_exit` during the pulse
/// of the stick-slip cycle at the band edge |v| = v_e (v continuous), every `creep_enter` on the
/// entry threshold with the velocity set to v_qs (|v_qs| <= 0.99 v_e), |v| <= v_e while creeping;
/// the full band has no creep events, and the runs agree on the headline numbers.
#[test]
fn creep_mode_switches_at_the_band_edge() {
    let p = stiff_band_params();
    let ve = p.regularization_speed_m_s;
    let m = model(p, step(304.0, 25.0), FrictionModel::Regularized);
    let shot = run(&m, 30.0, 1e-8);
    let tr = shot.steps.as_ref().unwrap();
    let vars = |i: usize| JetVars {
        current_a: tr.current_a[i],
        coil_pos_m: tr.coil_pos_m[i],
        coil_vel_m_s: tr.coil_vel_m_s[i],
        tip_pos_m: tr.tip_pos_m[i],
        tip_vel_m_s: tr.tip_vel_m_s[i],
        pressure_pa: tr.pressure_pa[i],
        ..JetVars::default()
    };
    let (mut creeping, mut edge_exits, mut entries) = (m.is_creeping(), 0, 0);
    assert!(creeping, "starts at rest in a stiff band");
    let mut i = 0;
    for ev in &shot.events {
        // Steps up to the event: inside the band while creeping.
        while tr.t_s[i] < ev.t_s {
            if creeping {
                assert!(tr.tip_vel_m_s[i].abs() <= ve * (1.0 + 1e-9), "t {}: |v| {} > v_e", tr.t_s[i], tr.tip_vel_m_s[i]);
            }
            i += 1;
        }
        // tr[i] is the step end at the event (before), tr[i + 1] the state after its reset.
        let (before, after) = (vars(i), vars(i + 1));
        let q = creep::QuasiSteady::at(&p, &before);
        if ev.label == model::CREEP_EXIT {
            assert!(q.exit(&p).abs() < 1e-6, "t {}: exit function {}", ev.t_s, q.exit(&p));
            assert!((after.tip_vel_m_s - before.tip_vel_m_s).abs() < 1e-9, "v continuous at the exit");
            if ev.t_s < 0.025 {
                assert!((before.tip_vel_m_s.abs() / ve - 1.0).abs() < 1e-6, "t {}: exit at v = {}", ev.t_s, before.tip_vel_m_s);
                edge_exits += 1;
            }
            creeping = false;
        } else if ev.label == model::CREEP_ENTER {
            assert!(q.entry(&p, before.tip_vel_m_s).abs() < 1e-6, "t {}: entry function", ev.t_s);
            assert!((after.tip_vel_m_s - q.velocity()).abs() < 1e-12 && after.tip_vel_m_s.abs() <= creep::CREEP_ENTRY_SPEED * ve);
            entries += 1;
            creeping = true;
        }
        i += 1;
    }
    assert!(edge_exits >= 10 && entries >= 10, "the stick-slip cycle creeps each period: {edge_exits} {entries}");

    let full = run(&model(p, step(304.0, 25.0), FrictionModel::RegularizedFull), 30.0, 1e-8);
    assert!(full.events.iter().all(|e| !e.label.starts_with("creep")));
    assert!(shot.stats.n_steps * 2 < full.stats.n_steps, "{} vs {} steps", shot.stats.n_steps, full.stats.n_steps);
    let (a, b) = (shot.summary, full.summary);
    assert!((a.steady_jet_speed_m_s.unwrap() - b.steady_jet_speed_m_s.unwrap()).abs() < 1e-3);
    assert!((a.delivered_volume_m3 / b.delivered_volume_m3 - 1.0).abs() < 1e-5);
}

/// A user term on the piston turns the reduction off (its time derivative is unknown); terms on
/// other slots keep it.
#[test]
fn a_user_piston_force_integrates_the_full_band() {
    struct PistonForce;
    impl JetExtraTerms for PistonForce {
        fn terms(&self, _t: f64, _x: &JetVars, _v: f64) -> ExtraTerms {
            ExtraTerms { piston_force_n: 0.5, ..ExtraTerms::default() }
        }
    }
    let base = model(stiff_band_params(), step(304.0, 25.0), FrictionModel::Regularized);
    assert!(base.creep_enabled() && base.is_creeping());
    let pushed = base.clone().with_extra(Arc::new(PistonForce));
    assert!(!pushed.creep_enabled() && !pushed.is_creeping());
    assert!(run(&pushed, 30.0, 1e-6).events.iter().all(|e| !e.label.starts_with("creep")));
    assert!(base.with_extra(Arc::new(FlowFactor(0.9))).creep_enabled());
}

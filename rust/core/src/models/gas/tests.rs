//! Tests of the gas injector: parameters against the paper's tables, invariants of the runs,
//! SI vs dimensionless, parallel vs serial, the paper's chart features, Euler vs DOPRI5, effects.

use super::params::{AMBIENT_AREA_GROUP, BAR, PAPER_INDUCTANCE_RATIO};
use super::*;
use crate::hybrid::system::System;
use crate::{Method, SolveError};
use std::f64::consts::PI;
use std::sync::Arc;

const P9: f64 = 9.0 * BAR;

fn paper_model(pressure: f64) -> GasInjector {
    GasInjector::new(&DimensionlessParams::paper(), &GasEffects::none(), pressure).unwrap()
}

fn pulses(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|k| from + step * k as f64).collect()
}

fn tight() -> RunConfig {
    RunConfig::with_method(Method::Dopri5 { rtol: 1e-10, atol: 1e-10 })
}

/// A printed table value and half a unit of its last printed digit.
#[derive(Clone, Copy)]
struct Printed {
    value: f64,
    half_unit: f64,
}
fn printed(value: f64, decimals: i32) -> Printed {
    Printed { value, half_unit: 0.5 * 10f64.powi(-decimals) }
}
impl Printed {
    fn rel(&self) -> f64 {
        if self.value == 0.0 {
            0.0
        } else {
            self.half_unit / self.value.abs()
        }
    }
}

/// `computed` (from printed inputs combined as a product of powers `powers`) agrees with the
/// printed `table` value to rounding: the difference is within the rounding of the table value
/// plus the first-order propagation of the inputs' rounding.
fn agrees_to_rounding(what: &str, computed: f64, table: Printed, inputs: &[(Printed, f64)]) {
    let propagated: f64 = inputs.iter().map(|(p, power)| p.rel() * power.abs()).sum::<f64>() * computed.abs();
    let tol = table.half_unit + propagated;
    assert!(
        (computed - table.value).abs() <= tol,
        "{what}: computed {computed} vs table {} (allowed {tol:.3e})",
        table.value
    );
}

// ---------------------------------------------------------------- parameters

#[test]
fn paper_set_is_tables_3_and_4_exactly() {
    let p = DimensionlessParams::paper();
    assert_eq!((p.minus.g1, p.minus.g2, p.minus.l1, p.minus.l2, p.minus.theta), (0.0, 10.5, 0.0, 0.5, 1.40));
    assert_eq!((p.plus.g1, p.plus.g2, p.plus.l1, p.plus.l2, p.plus.theta), (3.34, 2.48, 0.0490, 0.0, 0.330));
    assert_eq!((p.zeta, p.g3, p.g4, p.g5, p.xi), (0.0500, 1.30, 1.70, -0.375, 0.550));
    assert!((p.i_g - 0.41538).abs() < 5e-6, "I_g = {}", p.i_g);
    assert!((p.scales.omega_n - 684.87).abs() < 5e-3);
    assert!(p.validate().is_ok());
}

#[test]
fn tables_2_and_5_agree_with_tables_3_and_4_to_rounding() {
    // Table 2 (measured) and Table 5 (fitted, physical), as printed.
    let k = printed(1.60e3, -1); // 1.60 N/mm = 1600 N/m, last digit 0.01 N/mm = 10 N/m
    let x_max = printed(0.300e-3, 6);
    let delta = printed(0.300e-3, 6);
    let s = printed(3.00e-6, 8);
    let r = printed(5.40, 2);
    let l_minus = printed(11.0e-3, 4);
    let l_plus = printed(2.60e-3, 5);
    let i_g = printed(1.00, 2);
    let c = printed(0.233, 3);
    let s_eq = printed(6.24e-6, 8);
    let f_fr = printed(0.816, 3);
    let f_n = printed(109.0, 0);
    let l_over_r = printed(2.04e-3, 5);
    let w = 2.0 * PI * f_n.value;
    let kx = k.value * x_max.value;
    let p_amb = 1.0e5;
    let v = 13.0;

    // Table 3/4 as printed.
    let zeta = printed(0.0500, 4);
    let g3 = printed(1.30, 2);
    let g4 = printed(1.70, 2);
    let g5 = printed(-0.375, 3);
    let theta_minus = printed(1.40, 2);
    let theta_plus = printed(0.330, 3);
    let g2_minus = printed(10.5, 1);
    let g1_plus = printed(3.34, 2);
    let g2_plus = printed(2.48, 2);
    let l1_plus = printed(0.0490, 4);
    let l2_minus = printed(0.500, 3);

    // M = k / omega_n^2 = 3.41 g (spec).
    agrees_to_rounding("M [g]", k.value / (w * w) * 1e3, printed(3.41, 2), &[(k, 1.0), (f_n, 2.0)]);
    // zeta <-> c: zeta = c omega_n / (2k).
    agrees_to_rounding("zeta", c.value * w / (2.0 * k.value), zeta, &[(c, 1.0), (f_n, 1.0), (k, 1.0)]);
    // g3 <-> S_eq, g4 <-> F_fr, g5 <-> (S, delta) (eq. 11).
    agrees_to_rounding("g3", p_amb * s_eq.value / kx, g3, &[(s_eq, 1.0), (k, 1.0), (x_max, 1.0)]);
    agrees_to_rounding("g4", f_fr.value / kx, g4, &[(f_fr, 1.0), (k, 1.0), (x_max, 1.0)]);
    let g5_computed = (p_amb * s.value - k.value * delta.value) / kx;
    // g5 is a difference: propagate absolute rounding of each term.
    let g5_tol = g5.half_unit
        + (p_amb * s.half_unit + k.half_unit * delta.value + k.value * delta.half_unit) / kx
        + g5_computed.abs() * (k.rel() + x_max.rel());
    assert!((g5_computed - g5.value).abs() <= g5_tol, "g5 {g5_computed} vs {}", g5.value);
    // Theta <-> L/R (eq. 14): Table 5's L/R and Table 2's L-/R both give Theta-; L+/R gives Theta+.
    agrees_to_rounding("Theta- from Table 5 L/R", l_over_r.value * w, theta_minus, &[(l_over_r, 1.0), (f_n, 1.0)]);
    agrees_to_rounding(
        "Theta- from Table 2 L-/R",
        l_minus.value / r.value * w,
        theta_minus,
        &[(l_minus, 1.0), (r, 1.0), (f_n, 1.0)],
    );
    agrees_to_rounding("Theta+", l_plus.value / r.value * w, theta_plus, &[(l_plus, 1.0), (r, 1.0), (f_n, 1.0)]);
    // The "+" set from eqs. 18-21 with Table 2's L+/L- and I_g = i_g R / V.
    let ratio = l_plus.value / l_minus.value;
    let ig = i_g.value * r.value / v;
    let ratio_in = [(l_plus, 1.0), (l_minus, 1.0)];
    agrees_to_rounding("g2+ (eq. 21)", g2_minus.value * ratio, g2_plus, &[(g2_minus, 1.0), ratio_in[0], ratio_in[1]]);
    agrees_to_rounding("l1+ (eq. 19)", l2_minus.value * ig * ratio, l1_plus, &[(l2_minus, 1.0), (i_g, 1.0), (r, 1.0), ratio_in[0], ratio_in[1]]);
    agrees_to_rounding("Theta+ (eq. 20)", theta_minus.value * ratio, theta_plus, &[(theta_minus, 1.0), ratio_in[0], ratio_in[1]]);
    // eq. 18: (1 - L+/L-) amplifies the ratio's rounding by L+/(L- - L+).
    let amp = ratio / (1.0 - ratio);
    agrees_to_rounding(
        "g1+ (eq. 18)",
        g2_minus.value * (1.0 - ratio) * ig,
        g1_plus,
        &[(g2_minus, 1.0), (i_g, 1.0), (r, 1.0), (l_plus, amp), (l_minus, amp)],
    );

    // The physical image of the paper set reproduces Tables 2 and 5 to rounding.
    let ph = PhysicalParams::paper();
    agrees_to_rounding("c from zeta", ph.damping, c, &[(zeta, 1.0), (k, 1.0), (f_n, 1.0)]);
    agrees_to_rounding("S_eq from g3", ph.area_equivalent, s_eq, &[(g3, 1.0), (k, 1.0), (x_max, 1.0)]);
    agrees_to_rounding("F_fr from g4", ph.friction, f_fr, &[(g4, 1.0), (k, 1.0), (x_max, 1.0)]);
    agrees_to_rounding("L- from Theta-", ph.minus.inductance, l_minus, &[(theta_minus, 1.0), (r, 1.0), (f_n, 1.0)]);
    agrees_to_rounding("L+ from Theta+", ph.plus.inductance, l_plus, &[(theta_plus, 1.0), (r, 1.0), (f_n, 1.0)]);
    agrees_to_rounding("i_g", ph.i_g, i_g, &[]);
    assert!((ph.area_ambient - s.value).abs() < 1e-15 && (ph.preload - delta.value).abs() < 1e-15);
    assert!((AMBIENT_AREA_GROUP - 0.625).abs() < 1e-15);
}

#[test]
fn conversions_round_trip() {
    let d = DimensionlessParams::paper();
    let back = d.to_physical().to_dimensionless();
    for ((n, a), (_, b)) in d.to_pairs().iter().zip(back.to_pairs()) {
        assert!((a - b).abs() <= 1e-13 * a.abs().max(1e-300), "{n}: {a} vs {b}");
    }
    let mut ph = PhysicalParams::paper();
    ph.stiffness *= 1.3;
    ph.mass *= 0.8;
    ph.damping = 0.5;
    ph.minus.c2 *= 1.1;
    ph.plus.emf1 *= 2.0;
    ph.minus.emf2 *= 0.5;
    ph.plus.inductance = 3.0e-3;
    let again = ph.to_dimensionless().to_physical();
    for ((n, a), (_, b)) in ph.to_pairs().iter().zip(again.to_pairs()) {
        if *n == "preload_m" || *n == "area_ambient_m2" {
            continue; // lumped into g5 (see AMBIENT_AREA_GROUP)
        }
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1e-300), "{n}: {a} vs {b}");
    }
    let g5 = |p: &PhysicalParams| p.to_dimensionless().g5;
    assert!((g5(&ph) - g5(&again)).abs() < 1e-13);
}

#[test]
fn other_supply_voltage_goes_through_the_physics() {
    let d = DimensionlessParams::paper();
    let same = d.at_supply_voltage(13.0).unwrap();
    for ((n, a), (_, b)) in d.to_pairs().iter().zip(same.to_pairs()) {
        assert!((a - b).abs() <= 1e-13 * a.abs().max(1e-300), "{n}: {a} vs {b}");
    }
    let h = d.at_supply_voltage(26.0).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs().max(1e-300);
    assert!(close(h.minus.g2, 2.0 * d.minus.g2) && close(h.plus.g2, 2.0 * d.plus.g2));
    assert!(close(h.plus.l1, 0.5 * d.plus.l1) && close(h.i_g, 0.5 * d.i_g));
    assert!(close(h.plus.g1, d.plus.g1) && close(h.minus.l2, d.minus.l2) && close(h.plus.theta, d.plus.theta));
    assert!(close(h.zeta, d.zeta) && close(h.g3, d.g3) && close(h.g5, d.g5));
    // The release current in amperes is the same physics: I0 halves.
    assert!(close(h.release_current(P9), 0.5 * d.release_current(P9)));
    assert!(matches!(d.at_supply_voltage(-1.0), Err(SolveError::InvalidInput(_))));
}

#[test]
fn derived_plus_set_is_continuous_and_follows_fitted_minus() {
    let d = DimensionlessParams::paper_derived_plus();
    let f = |b: &BranchGroups, i: f64| (b.g1 + b.g2 * i).powi(2);
    assert!((f(&d.minus, d.i_g) - f(&d.plus, d.i_g)).abs() < 1e-12);
    assert!((d.plus.g1 - 3.3306).abs() < 5e-5, "{}", d.plus.g1);
    // The table set jumps 0.4% at I_g (spec).
    let t = DimensionlessParams::paper();
    let jump = f(&t.plus, t.i_g) / f(&t.minus, t.i_g) - 1.0;
    assert!((jump - 0.004).abs() < 5e-4, "jump {jump}");
    // Freed "-" groups carry the "+" set with them (eqs. 18-21, L+/L- and I_g fixed).
    let fitted = d.with_fitted_minus(11.0, 1.5, 0.6);
    let exact = DimensionlessParams { minus: fitted.minus, ..d }.with_derived_plus(PAPER_INDUCTANCE_RATIO);
    for (a, b) in [
        (fitted.plus.g1, exact.plus.g1),
        (fitted.plus.g2, exact.plus.g2),
        (fitted.plus.l1, exact.plus.l1),
        (fitted.plus.theta, exact.plus.theta),
    ] {
        assert!((a - b).abs() < 1e-12 * b.abs(), "{a} vs {b}");
    }
    let ft = t.with_fitted_minus(11.0, 1.40, 0.5);
    assert!((ft.plus.g1 - 3.34 * 11.0 / 10.5).abs() < 1e-12 && ft.plus.theta == t.plus.theta);
}

#[test]
fn validation_names_the_parameter_its_value_and_range() {
    let d = DimensionlessParams::paper();
    let msg = |r: Result<DimensionlessParams, SolveError>| match r {
        Err(SolveError::InvalidInput(m)) => m,
        other => panic!("expected InvalidInput, got {other:?}"),
    };
    let m = msg(d.with_pairs(&[("xi".into(), 1.5)]));
    assert!(m.contains("xi = 1.5") && m.contains("[0, 1]"), "{m}");
    let m = msg(d.with_pairs(&[("theta_minus".into(), f64::NAN)]));
    assert!(m.contains("theta_minus = NaN"), "{m}");
    let m = msg(d.with_pairs(&[("bogus".into(), 1.0)]));
    assert!(m.contains("bogus") && m.contains("g2_minus"), "{m}");
    let ph = PhysicalParams::paper();
    let m = match ph.with_pairs(&[("stiffness_n_per_m".into(), -5.0)]) {
        Err(SolveError::InvalidInput(m)) => m,
        other => panic!("{other:?}"),
    };
    assert!(m.contains("stiffness_n_per_m = -5"), "{m}");
    for p in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = GasInjector::new(&d, &GasEffects::none(), p).unwrap_err();
        assert!(e.to_string().contains("pressure"), "{e}");
    }
    // At or below ambient nothing flows out (and friction would hold the needle open): refused in
    // both forms, naming the ambient pressure; just above it the model runs.
    for p in [0.5e5, 1.0e5] {
        let e = GasInjector::new(&d, &GasEffects::none(), p).unwrap_err().to_string();
        assert!(e.contains("not above the ambient pressure 1 bar"), "{e}");
        let e = GasInjectorSi::new(&ph, p).unwrap_err().to_string();
        assert!(e.contains("not above the ambient pressure 1 bar"), "{e}");
    }
    assert!(GasInjector::new(&d, &GasEffects::none(), 1.5e5).is_ok());
    let bad = GasEffects { xi_seat_delta: 0.5, ..GasEffects::none() }; // xi + d = 1.05 > 1
    let e = GasInjector::new(&d, &bad, P9).unwrap_err().to_string();
    assert!(e.contains("xi_seat_delta = 0.5") && e.contains("(-0.55, 0.4"), "{e}");
    let bad = GasEffects { lift_saturation: 0.95, ..GasEffects::none() };
    assert!(GasInjector::new(&d, &bad, P9).unwrap_err().to_string().contains("lift_saturation = 0.95"));
    let m = paper_model(P9);
    let e = chart(&m, &[1.0, -2.0], &RunConfig::default(), false).unwrap_err().to_string();
    assert!(e.contains("injection_time_ms[1] = -2"), "{e}");
    assert!(chart(&m, &[], &RunConfig::default(), false).is_err());
    let e = injected_mass_mg(&m, 2.0, &RunConfig::with_method(Method::Euler { dt: 0.0 })).unwrap_err();
    assert!(e.to_string().contains("dt_ms = 0"), "{e}");
}

#[test]
fn release_current_and_full_open_rate_at_9_bar() {
    let d = DimensionlessParams::paper();
    let i0 = d.release.i0(P9, d.conditions.ambient_pressure);
    assert!((i0 - 1.0325).abs() < 5e-5, "i0 = {i0}");
    assert!((d.release_current(P9) - 0.4289).abs() < 5e-5);
    assert!((d.conditions.gas.flow_function() - 0.68473).abs() < 5e-6);
    // 4.2503 mg/ms = 4.2503e-3 kg/s
    assert!((d.full_open_mass_flow(P9) * 1e3 - 4.2503).abs() < 5e-5);
}

// ---------------------------------------------------------------- runs

#[test]
fn long_pulse_slope_is_the_full_open_rate() {
    let m = paper_model(P9);
    let c = chart(&m, &[5.0, 6.0], &RunConfig::default(), false).unwrap();
    let slope = c[1] - c[0];
    assert!((slope - 4.2503).abs() < 4.2503 * 1e-4, "slope {slope} mg/ms");
    // Masses scale with A_FO (spec).
    let mut d = DimensionlessParams::paper();
    d.a_fo *= 2.0;
    let m2 = GasInjector::new(&d, &GasEffects::none(), P9).unwrap();
    let c2 = chart(&m2, &[5.0, 6.0], &RunConfig::default(), false).unwrap();
    assert!((c2[0] - 2.0 * c[0]).abs() < 1e-12 * c[0] && (c2[1] - 2.0 * c[1]).abs() < 1e-12 * c[1]);
}

fn check_invariants(inj: &Injection, what: &str) {
    let tr = &inj.trajectory;
    assert!(tr.len() > 2, "{what}");
    for k in 0..tr.len() {
        assert!((0.0..=1.0).contains(&tr.lift[k]), "{what}: lift {} at {}", tr.lift[k], tr.t_s[k]);
        assert!(tr.mass_flow_mg_per_ms[k] >= 0.0, "{what}");
        if k > 0 {
            assert!(tr.t_s[k] >= tr.t_s[k - 1], "{what}: time goes back");
            assert!(tr.mass_mg[k] >= tr.mass_mg[k - 1], "{what}: mass decreases at {}", tr.t_s[k]);
        }
    }
    for e in &inj.events {
        if e.label.starts_with("impact") || e.label.starts_with("rest") {
            assert!(e.velocity_after_m_s.abs() <= e.velocity_before_m_s.abs(), "{what}: KE grows at {e:?}");
        }
    }
    assert_eq!(*tr.mass_mg.last().unwrap(), inj.mass_mg, "{what}");
    assert_eq!(inj.events.last().map(|e| e.label), Some("rest_seat").filter(|_| inj.opened).or(Some("pulse_end")), "{what}");
}

#[test]
fn trajectories_keep_the_invariants() {
    let all_effects = GasEffects {
        lift_saturation: 0.3,
        tau_eddy_ms: 0.2,
        source_resistance_ohm: 0.5,
        tau_off_ms: 0.3,
        gap_force_gain: 0.2,
        xi_seat_delta: -0.2,
        rail_compliance: 0.05,
    };
    for effects in [GasEffects::none(), all_effects] {
        let m = GasInjector::new(&DimensionlessParams::paper(), &effects, P9).unwrap();
        for (t, cfg) in [(1.0, RunConfig::default()), (2.2, RunConfig::default()), (5.0, RunConfig::with_method(PAPER_EULER))] {
            let inj = simulate(&m, t, &[], &cfg).unwrap();
            check_invariants(&inj, &format!("{t} ms, {effects:?}"));
            assert!(inj.choked);
        }
    }
}

#[test]
fn dense_samples_come_from_the_interpolant() {
    let m = paper_model(P9);
    let times = [6.0, 0.5, 2.0, 2.0001, 1.5, 30.0];
    let inj = simulate(&m, 2.0, &times, &RunConfig::default()).unwrap();
    let s = &inj.samples;
    assert_eq!(s.len(), times.len());
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    for (a, b) in s.t_s.iter().zip(&sorted) {
        assert!((a - b * 1e-3).abs() < 1e-15);
    }
    assert_eq!(s.lift[0], 0.0); // 0.5 ms: before the needle starts
    assert!(s.current_a[2] > 0.0 && s.current_a[3] == 0.0, "current before / just after the pulse end");
    assert_eq!(*s.mass_mg.last().unwrap(), inj.mass_mg); // after the end: the final state
    // A dense sample agrees with the trajectory's neighbouring step ends.
    let k = inj.trajectory.t_s.partition_point(|&t| t < 1.5e-3);
    let (m0, m1) = (inj.trajectory.mass_mg[k - 1], inj.trajectory.mass_mg[k]);
    assert!(s.mass_mg[1] >= m0 && s.mass_mg[1] <= m1);
}

#[test]
fn si_and_dimensionless_forms_give_the_same_chart() {
    let dimless = paper_model(P9);
    let si = GasInjectorSi::new(&PhysicalParams::paper(), P9).unwrap();
    let ts = [1.2, 1.5, 1.7, 2.0, 2.4, 3.0, 4.0, 5.5];
    let a = chart(&dimless, &ts, &tight(), false).unwrap();
    // The SI state spans 1e-5 (kg) to 1 (A): an absolute tolerance far below the smallest scale.
    let si_cfg = RunConfig::with_method(Method::Dopri5 { rtol: 1e-10, atol: 1e-16 });
    let b = chart(&si, &ts, &si_cfg, false).unwrap();
    for ((t, x), y) in ts.iter().zip(&a).zip(&b) {
        assert!((x - y).abs() < 1e-5, "{t} ms: dimensionless {x} mg vs SI {y} mg");
    }
    // Euler, the paper's way: the same to Euler's accuracy.
    let e = RunConfig::with_method(PAPER_EULER);
    let ae = chart(&dimless, &[1.5, 5.0], &e, false).unwrap();
    let be = chart(&si, &[1.5, 5.0], &e, false).unwrap();
    for (x, y) in ae.iter().zip(&be) {
        assert!((x - y).abs() < 1e-3, "Euler: {x} vs {y}");
    }
}

#[test]
fn parallel_chart_equals_serial_bit_for_bit() {
    let m = paper_model(P9);
    let ts = pulses(1.0, 6.0, 0.05);
    for cfg in [RunConfig::default(), RunConfig::with_method(PAPER_EULER)] {
        let s = chart(&m, &ts, &cfg, false).unwrap();
        let p = chart(&m, &ts, &cfg, true).unwrap();
        assert!(s.iter().zip(&p).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
    // Order and duplicates: results in the caller's order.
    let shuffled = [3.0, 1.5, 3.0, 2.0];
    let c = chart(&m, &shuffled, &RunConfig::default(), true).unwrap();
    let sorted = chart(&m, &[1.5, 2.0, 3.0], &RunConfig::default(), true).unwrap();
    assert_eq!((c[0], c[1], c[2], c[3]), (sorted[2], sorted[0], sorted[2], sorted[1]));
    // One pulse alone integrates its opening phase with different steps: same to the tolerance.
    for (t, x) in [1.5, 2.0, 3.0].iter().zip(&sorted) {
        let single = injected_mass_mg(&m, *t, &RunConfig::default()).unwrap();
        assert!((single - x).abs() < 1e-4, "{t} ms: chart {x} vs single {single}");
    }
}

#[test]
fn no_lift_means_no_mass() {
    // Beyond ~24.5 bar the free-flight net force at full current cannot beat friction (spec).
    let m = paper_model(25.0 * BAR);
    let c = chart(&m, &[1.0, 5.0, 20.0], &RunConfig::default(), true).unwrap();
    assert_eq!(c, vec![0.0, 0.0, 0.0]);
    let inj = simulate(&m, 20.0, &[], &RunConfig::default()).unwrap();
    assert!(!inj.opened && inj.events.iter().all(|e| e.label != "release_seat"));
    // 5 V: V/R = 0.93 A never reaches i0 = 1.03 A at 9 bar.
    let low = DimensionlessParams::paper().at_supply_voltage(5.0).unwrap();
    let m = GasInjector::new(&low, &GasEffects::none(), P9).unwrap();
    assert_eq!(chart(&m, &[2.0, 10.0], &RunConfig::default(), false).unwrap(), vec![0.0, 0.0]);
    // Pulses shorter than the needle-start delay inject nothing; zero-length pulses too.
    let m = paper_model(P9);
    let c = chart(&m, &[0.0, 0.5, 1.0, 1.05], &RunConfig::default(), false).unwrap();
    assert_eq!(c, vec![0.0; 4]);
    assert_eq!(injected_mass_mg(&m, 0.0, &RunConfig::default()).unwrap(), 0.0);
}

/// Paper features at 9 bar (section 1, Figs. 3-5). The model is this project's reading (docs/models/gas.md); these
/// check the qualitative picture and bound where the features sit, not the paper's numbers.
#[test]
fn paper_features_at_9_bar() {
    let m = paper_model(P9);
    let ts = pulses(1.0, 6.0, 0.05);
    let c = chart(&m, &ts, &RunConfig::default(), true).unwrap();
    // Non-monotonic below ~4 ms: negative slopes exist, and only below 4 ms.
    let falling: Vec<f64> = (1..ts.len()).filter(|&k| c[k] < c[k - 1]).map(|k| ts[k]).collect();
    assert!(!falling.is_empty());
    assert!(falling.iter().all(|&t| t < 4.0), "{falling:?}");
    assert!(falling.iter().any(|&t| (1.8..=2.5).contains(&t)), "{falling:?}");
    // Linear above 4 ms at the full-open rate.
    for k in ts.iter().position(|&t| t >= 4.0).unwrap() + 1..ts.len() {
        let slope = (c[k] - c[k - 1]) / 0.05;
        assert!((slope - 4.2503).abs() < 0.01, "slope {slope} at {}", ts[k]);
    }
    // Start delay, opening bounces, closing bounces of a 6 ms pulse.
    let inj = simulate(&m, 6.0, &[], &RunConfig::default()).unwrap();
    let at = |label: &str| inj.events.iter().find(|e| e.label == label).map(|e| e.t_s * 1e3).unwrap();
    let start = at("release_seat");
    let open_rest = at("rest_stop");
    assert!((0.9..1.3).contains(&start), "needle-start delay {start} ms");
    assert!((2.5..5.0).contains(&open_rest), "opening bounces end at {open_rest} ms");
    let closing = inj.end_s * 1e3 - 6.0;
    assert!((2.0..4.0).contains(&closing), "closing bounces last {closing} ms");
}

#[test]
fn opening_limit_of_the_release_law() {
    // The paper says the needle did not open above 11 bar at 13 V; eq. 17 (this project's reading, docs/models/gas.md)
    // opens it up to ~24.5 bar. Report, do not force.
    let cfg = RunConfig::default();
    for bar in [11.0, 12.0, 24.0] {
        let m = paper_model(bar * BAR);
        assert!(injected_mass_mg(&m, 20.0, &cfg).unwrap() > 0.0, "{bar} bar");
    }
    assert_eq!(injected_mass_mg(&paper_model(24.6 * BAR), 20.0, &cfg).unwrap(), 0.0);
}

/// Euler at the paper's 1/3200 ms against DOPRI5 at rtol 1e-10. Euler is first order: its error
/// in the linear zone is a constant offset from the opening transient (~5e-4 mg at this step),
/// and halving the step halves it. In the bounce zone the chart is sensitive to the impact
/// times (a bounce more or less moves the mass by tenths of a mg), so Euler differs by up to a
/// few hundredths there.
#[test]
fn euler_at_the_paper_step_against_dopri5() {
    let m = paper_model(P9);
    let ts = pulses(1.0, 6.0, 0.05);
    let reference = chart(&m, &ts, &tight(), true).unwrap();
    let euler = chart(&m, &ts, &RunConfig::with_method(PAPER_EULER), true).unwrap();
    let half = chart(&m, &ts, &RunConfig::with_method(Method::Euler { dt: 1.0 / 6400.0 }), true).unwrap();
    let mut worst_bounce: f64 = 0.0;
    for k in 0..ts.len() {
        let (e, h) = (euler[k] - reference[k], half[k] - reference[k]);
        if ts[k] >= 4.0 {
            assert!(e.abs() < 1e-3, "linear zone {}: {e}", ts[k]);
            let ratio = e / h;
            assert!((1.6..2.4).contains(&ratio), "first order at {}: {e} / {h}", ts[k]);
        } else {
            worst_bounce = worst_bounce.max(e.abs());
        }
    }
    assert!(worst_bounce < 0.3, "bounce zone {worst_bounce} mg");
}

/// The closed-form closing phase against the numerical path at a tight tolerance, on the paper
/// set with and without the effects that keep the closing phase linear, and with a remanent force
/// (g1- > 0, so gap_dependent_force changes the stiffness) and an overdamped needle; and with the
/// decaying coil forces of eddy_current_lag and current_decay, alone and together. The
/// reference is DOPRI5 at rtol 1e-12 with event times located to 1e-15 of the run (at the
/// default 1e-12 its own event-location error is ~1e-9 mg). `lift_saturated_flow`'s clip puts a
/// kink into the flow integrand that DOPRI5 does not locate (and a plateau, where a bounce's
/// apex barely exceeds 1 - s, that a step can jump): there the reference is good to a few 1e-9 mg
/// only (5e-9 here; it converges to the closed form as its tolerance falls), and the closed
/// form's saturated integral is checked against quadrature in `closing/flow.rs`.
#[test]
fn closed_form_closing_agrees_with_the_numerical_path() {
    let ts = pulses(1.0, 6.0, 0.25);
    let remanent = DimensionlessParams { minus: BranchGroups { g1: 0.5, ..DimensionlessParams::paper().minus }, ..DimensionlessParams::paper() };
    let eddy = GasEffects { tau_eddy_ms: 0.15, ..GasEffects::none() };
    let decay = GasEffects { tau_off_ms: 0.15, ..GasEffects::none() };
    let both = GasEffects { tau_eddy_ms: 0.15, tau_off_ms: 0.4, ..GasEffects::none() };
    let cases: Vec<(&str, DimensionlessParams, GasEffects, f64)> = vec![
        ("paper", DimensionlessParams::paper(), GasEffects::none(), 1e-10),
        ("gap+asym+droop", remanent, GasEffects { gap_force_gain: 0.8, xi_seat_delta: 0.2, source_resistance_ohm: 1.0, ..GasEffects::none() }, 1e-10),
        ("frictionless", DimensionlessParams { g4: 0.0, ..DimensionlessParams::paper() }, GasEffects::none(), 1e-10),
        ("overdamped", DimensionlessParams { zeta: 1.5, ..DimensionlessParams::paper() }, GasEffects::none(), 1e-10),
        ("saturation", DimensionlessParams::paper(), GasEffects { lift_saturation: 0.3, ..GasEffects::none() }, 2e-8),
        ("eddy", DimensionlessParams::paper(), eddy, 1e-9),
        ("eddy, remanent, overdamped", DimensionlessParams { zeta: 1.5, ..remanent }, GasEffects { tau_eddy_ms: 0.6, ..GasEffects::none() }, 1e-9),
        ("decay", DimensionlessParams::paper(), decay, 1e-9),
        ("decay, remanent, frictionless", DimensionlessParams { g4: 0.0, ..remanent }, GasEffects { tau_off_ms: 0.5, ..GasEffects::none() }, 1e-9),
        ("eddy+decay", DimensionlessParams::paper(), both, 1e-9),
        ("eddy+decay, remanent, asym", remanent, GasEffects { xi_seat_delta: 0.1, ..both }, 1e-9),
    ];
    for (name, d, e, tol) in cases {
        let m = GasInjector::new(&d, &e, P9).unwrap();
        let mut cfg = RunConfig::with_method(Method::Dopri5 { rtol: 1e-12, atol: 1e-12 });
        cfg.options.event_tol = 1e-15;
        let exact = chart(&m, &ts, &RunConfig { closing: Closing::Analytic, ..cfg }, true).unwrap();
        let numerical = chart(&m, &ts, &RunConfig { closing: Closing::Numerical, ..cfg }, true).unwrap();
        assert!(exact.iter().any(|&x| x > 1.0), "{name}: the needle opens");
        for k in 0..ts.len() {
            assert!((exact[k] - numerical[k]).abs() <= tol, "{name} at {} ms: {} vs {}", ts[k], exact[k], numerical[k]);
        }
    }
}

/// The closing phases the closed form does not take stay numerical: "analytic" falls back to
/// the integrator, bit for bit (rail_pressure_drop; gap_dependent_force with a decaying coil
/// force; a forcing rate at a decay rate of an overdamped needle; tau_off = tau_e; a stiffness
/// below K_MIN).
#[test]
fn nonlinear_closing_phases_stay_numerical() {
    let ts = [1.5, 2.5, 5.0];
    let paper = DimensionlessParams::paper();
    // zeta = 1.5: D(r) = r^2 - 3 r + 1 = 0 at r = 2.618 (tau = 1 / (2.618 omega_n)).
    let overdamped = DimensionlessParams { zeta: 1.5, ..paper };
    let tau_resonant = 1.0 / ((1.5 + 1.25f64.sqrt()) * 1e-3 * paper.scales.omega_n);
    for (d, e) in [
        (paper, GasEffects { rail_compliance: 0.05, ..GasEffects::none() }),
        (paper, GasEffects { rail_compliance: 0.05, tau_eddy_ms: 0.2, ..GasEffects::none() }),
        (paper, GasEffects { gap_force_gain: 0.5, tau_eddy_ms: 0.2, ..GasEffects::none() }),
        (paper, GasEffects { gap_force_gain: 0.5, tau_off_ms: 0.2, ..GasEffects::none() }),
        (overdamped, GasEffects { tau_eddy_ms: tau_resonant, ..GasEffects::none() }),
        (paper, GasEffects { tau_eddy_ms: 0.2, tau_off_ms: 0.2, ..GasEffects::none() }),
    ] {
        let m = GasInjector::new(&d, &e, P9).unwrap();
        let a = chart(&m, &ts, &RunConfig { closing: Closing::Analytic, ..RunConfig::default() }, false).unwrap();
        let b = chart(&m, &ts, &RunConfig { closing: Closing::Numerical, ..RunConfig::default() }, false).unwrap();
        assert_eq!(a, b, "{e:?}");
    }
    // A remanent force that overcomes the spring through the gap gain (k = 1 - g1-^2 g < K_MIN).
    let d = DimensionlessParams { minus: BranchGroups { g1: 1.0, ..DimensionlessParams::paper().minus }, ..DimensionlessParams::paper() };
    let m = GasInjector::new(&d, &GasEffects { gap_force_gain: 1.0, ..GasEffects::none() }, P9).unwrap();
    let a = chart(&m, &ts, &RunConfig { closing: Closing::Analytic, ..RunConfig::default() }, false);
    let b = chart(&m, &ts, &RunConfig { closing: Closing::Numerical, ..RunConfig::default() }, false);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

/// eddy_current_lag and current_decay take the closed form: it differs from the numerical closing
/// by the latter's own error (at the default tolerance), and is the same in parallel and serial.
#[test]
fn decaying_coil_forces_take_the_closed_form() {
    let ts = pulses(1.0, 6.0, 0.05);
    for e in [
        GasEffects { tau_eddy_ms: 0.15, ..GasEffects::none() },
        GasEffects { tau_off_ms: 0.15, ..GasEffects::none() },
        GasEffects { tau_eddy_ms: 0.15, tau_off_ms: 0.4, ..GasEffects::none() },
    ] {
        let m = GasInjector::new(&DimensionlessParams::paper(), &e, P9).unwrap();
        let cfg = RunConfig { closing: Closing::Analytic, ..RunConfig::default() };
        let a = chart(&m, &ts, &cfg, false).unwrap();
        let b = chart(&m, &ts, &RunConfig { closing: Closing::Numerical, ..RunConfig::default() }, false).unwrap();
        assert_ne!(a, b, "{e:?}");
        let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-5, "{e:?}: {worst}");
        assert_eq!(a, chart(&m, &ts, &cfg, true).unwrap(), "{e:?}: parallel");
        assert_eq!(a, chart(&m, &ts, &RunConfig::default(), true).unwrap(), "{e:?}: auto");
    }
}

/// Both closings of one pulse at the tight reference tolerance (as in
/// `closed_form_closing_agrees_with_the_numerical_path`).
fn both_closings(m: &GasInjector, pulse_ms: f64) -> (Injection, Injection) {
    let mut cfg = RunConfig::with_method(Method::Dopri5 { rtol: 1e-12, atol: 1e-12 });
    cfg.options.event_tol = 1e-15;
    let exact = simulate(m, pulse_ms, &[], &RunConfig { closing: Closing::Analytic, ..cfg }).unwrap();
    let numerical = simulate(m, pulse_ms, &[], &RunConfig { closing: Closing::Numerical, ..cfg }).unwrap();
    (exact, numerical)
}

/// The events after the pulse end: (label, time [ms]).
fn closing_events(inj: &Injection) -> Vec<(&'static str, f64)> {
    let k = inj.events.iter().position(|e| e.label == "pulse_end").unwrap();
    inj.events[k..].iter().map(|e| (e.label, e.t_s * 1e3)).collect()
}

fn assert_same_events(what: &str, a: &Injection, b: &Injection, tol_ms: f64) {
    let (ea, eb) = (closing_events(a), closing_events(b));
    assert_eq!(ea.iter().map(|e| e.0).collect::<Vec<_>>(), eb.iter().map(|e| e.0).collect::<Vec<_>>(), "{what}");
    for (x, y) in ea.iter().zip(&eb) {
        assert!((x.1 - y.1).abs() < tol_ms, "{what}: {} at {} vs {} ms", x.0, x.1, y.1);
    }
}

/// A pulse too short to open the needle, with eddy_current_lag and current_decay at 12 bar and
/// a strong gas force (g3 P - g5 + g4 > F_em(I0)): after the pulse the decaying current still
/// holds F_static(I) above F_em(I0) while the lagged force rises towards it, so the run goes on
/// on the seat (`can_stop`); the lagged force peaks where it meets the falling F_static(I), and
/// the run ends there (`ForcePeak`). Earlier the numerical path missed that stop by its event
/// tolerance (on the pre-crossing side F < F_static(I)) and ran on to the branch switch. A
/// slightly longer pulse lifts the needle off the seat after the pulse end (the lagged force
/// crosses the release margin): release, branch switch in flight, stick and slip, in closed form.
#[test]
fn the_lagged_force_peak_ends_the_run_and_a_late_lift_off_is_taken() {
    let d = DimensionlessParams { g3: 1.6, g4: 2.5, ..DimensionlessParams::paper() };
    let e = GasEffects { tau_eddy_ms: 0.5, tau_off_ms: 0.5, ..GasEffects::none() };
    let m = GasInjector::new(&d, &e, 12.0 * BAR).unwrap();
    for pulse in [1.5, 1.6] {
        let (exact, numerical) = both_closings(&m, pulse);
        assert_eq!(closing_events(&exact).iter().map(|e| e.0).collect::<Vec<_>>(), ["pulse_end", "force_peak"], "{pulse}");
        assert_same_events(&format!("{pulse} ms"), &exact, &numerical, 1e-9);
        assert_eq!((exact.mass_mg, exact.opened), (0.0, false));
        // Both end the run at the peak.
        assert!((exact.end_s - numerical.end_s).abs() < 1e-12, "{pulse}: {} vs {}", exact.end_s, numerical.end_s);
    }
    let (exact, numerical) = both_closings(&m, 1.7);
    let labels: Vec<_> = closing_events(&exact).iter().map(|e| e.0).collect();
    assert_eq!(&labels[..4], &["pulse_end", "release_seat", "branch_minus", "stick"], "{labels:?}");
    assert!(labels.contains(&"slip"));
    assert_same_events("1.7 ms", &exact, &numerical, 1e-9);
    assert!(exact.mass_mg > 0.0 && (exact.mass_mg - numerical.mass_mg).abs() < 1e-9, "{} vs {}", exact.mass_mg, numerical.mass_mg);
}

/// current_decay: the branch switches from "+" to "-" where the decaying current falls through
/// I_g, tau_off ln(i(pulse end) / i_g) after the pulse end, in flight or on the lift stop; the
/// closed form takes it as a time event and agrees with the numerical path.
#[test]
fn the_branch_switch_of_a_decaying_current() {
    let tau_off_ms = 0.15;
    let m = GasInjector::new(&DimensionlessParams::paper(), &GasEffects { tau_off_ms, ..GasEffects::none() }, P9).unwrap();
    let i_g_a = m.params().i_g * m.params().current_scale();
    for (pulse, before) in [(2.2, "pulse_end"), (5.0, "pulse_end")] {
        let (exact, numerical) = both_closings(&m, pulse);
        let k = exact.events.iter().position(|e| e.label == "pulse_end").unwrap();
        let j = exact.trajectory.t_s.iter().rposition(|&t| t == exact.events[k].t_s).unwrap();
        let i_end = exact.trajectory.current_a[j];
        assert!(i_end > i_g_a, "{pulse}: on the '+' branch at the pulse end ({i_end} A)");
        let t_switch = pulse + tau_off_ms * (i_end / i_g_a).ln();
        let sw = exact.events.iter().find(|e| e.label == "branch_minus").unwrap();
        assert!((sw.t_s * 1e3 - t_switch).abs() < 1e-12, "{pulse}: {} vs {t_switch} ms", sw.t_s * 1e3);
        assert_eq!(exact.events[k].label, before);
        assert_same_events(&format!("{pulse} ms"), &exact, &numerical, 1e-9);
        assert!((exact.mass_mg - numerical.mass_mg).abs() < 1e-9, "{pulse}: {} vs {}", exact.mass_mg, numerical.mass_mg);
    }
    // At 2.2 ms the switch comes in flight (its velocities are not zero), at 5 ms on the lift stop.
    let (exact, _) = both_closings(&m, 2.2);
    let sw = exact.events.iter().find(|e| e.label == "branch_minus").unwrap();
    assert!(sw.velocity_before_m_s != 0.0 && sw.velocity_before_m_s == sw.velocity_after_m_s);
    let (exact, _) = both_closings(&m, 5.0);
    let sw = exact.events.iter().find(|e| e.label == "branch_minus").unwrap();
    assert_eq!((sw.lift_before, sw.velocity_before_m_s), (1.0, 0.0));
}

/// "auto" is the closed form for DOPRI5 and RK4 and the numerical closing for Euler.
#[test]
fn auto_closing_is_analytic_except_for_euler() {
    let m = paper_model(P9);
    let ts = [1.5, 2.5, 5.0];
    for (method, analytic) in [(Method::Dopri5 { rtol: 1e-8, atol: 1e-8 }, true), (Method::Rk4 { dt: 1e-3 }, true), (PAPER_EULER, false)] {
        let auto = chart(&m, &ts, &RunConfig::with_method(method), false).unwrap();
        let pick = if analytic { Closing::Analytic } else { Closing::Numerical };
        let other = if analytic { Closing::Numerical } else { Closing::Analytic };
        assert_eq!(auto, chart(&m, &ts, &RunConfig { closing: pick, ..RunConfig::with_method(method) }, false).unwrap());
        assert_ne!(auto, chart(&m, &ts, &RunConfig { closing: other, ..RunConfig::with_method(method) }, false).unwrap());
    }
    assert!(Closing::from_name("exact").unwrap_err().to_string().contains("'auto', 'analytic', 'numerical'"));
}

/// A trace through a closed-form closing phase: dense samples from the closed form agree with
/// the numerical trace, and one pulse's mass is the chart's single-pulse mass.
#[test]
fn closed_form_traces_agree_with_the_numerical_ones() {
    let m = paper_model(P9);
    let times: Vec<f64> = (0..60).map(|k| 2.0 + 0.05 * k as f64).collect();
    let mut cfg = RunConfig::with_method(Method::Dopri5 { rtol: 1e-12, atol: 1e-12 });
    cfg.options.event_tol = 1e-15;
    let a = simulate(&m, 2.0, &times, &RunConfig { closing: Closing::Analytic, ..cfg }).unwrap();
    let b = simulate(&m, 2.0, &times, &RunConfig { closing: Closing::Numerical, ..cfg }).unwrap();
    for k in 0..times.len() {
        assert!((a.samples.lift[k] - b.samples.lift[k]).abs() < 1e-8, "lift at {} ms", times[k]);
        assert!((a.samples.mass_mg[k] - b.samples.mass_mg[k]).abs() < 1e-9, "mass at {} ms", times[k]);
    }
    let labels = |i: &Injection| i.events.iter().map(|e| e.label).collect::<Vec<_>>();
    assert_eq!(labels(&a), labels(&b));
    check_invariants(&a, "closed-form trace");
    assert_eq!(a.mass_mg, injected_mass_mg(&m, 2.0, &RunConfig { closing: Closing::Analytic, ..cfg }).unwrap());
    // The closed-form closing reports sub-steps: a smooth trace, not only the events.
    let closing_points = a.trajectory.t_s.iter().filter(|&&t| t > 2.0e-3).count();
    assert!(closing_points > 2 * a.events.len(), "{closing_points} points");
}

// ---------------------------------------------------------------- effects

/// Mass of a 5 ms pulse (linear zone: smooth in the parameters) and of a 2.2 ms one.
fn masses(effects: &GasEffects) -> [f64; 2] {
    let m = GasInjector::new(&DimensionlessParams::paper(), effects, P9).unwrap();
    let c = chart(&m, &[2.2, 5.0], &tight(), false).unwrap();
    [c[0], c[1]]
}

#[test]
fn effects_are_off_at_null_and_differentiable_there() {
    let base = masses(&GasEffects::none());
    let set = |name: &str, v: f64| GasEffects::none().with_pairs(&[(name.to_string(), v)]).unwrap();
    // Every effect explicitly at its null value is the base model, bit for bit.
    for info in GAS_EFFECTS.iter() {
        let at_null = masses(&set(info.parameter, info.null));
        assert_eq!(at_null[1].to_bits(), base[1].to_bits(), "{}", info.name);
    }
    // Difference quotients at eps and eps/2 agree (a derivative exists at the null value) and
    // the effect is visible at a moderate value.
    let cases: [(&str, f64, f64); 7] = [
        ("lift_saturation", 1e-3, 0.3),
        ("tau_eddy_ms", 1e-3, 0.3),
        ("source_resistance_ohm", 1e-2, 1.0),
        ("tau_off_ms", 1e-3, 0.3),
        ("gap_force_gain", 1e-3, 0.5),
        ("xi_seat_delta", 1e-3, -0.2),
        ("rail_compliance", 1e-4, 0.05),
    ];
    for (name, eps, moderate) in cases {
        let d1 = (masses(&set(name, eps))[1] - base[1]) / eps;
        let d2 = (masses(&set(name, 0.5 * eps))[1] - base[1]) / (0.5 * eps);
        assert!((d1 - d2).abs() <= 0.1 * d1.abs().max(d2.abs()) + 1e-3, "{name}: {d1} vs {d2}");
        let big = masses(&set(name, moderate));
        assert!((big[0] - base[0]).abs() + (big[1] - base[1]).abs() > 1e-3, "{name} has no visible effect: {big:?}");
    }
    // Signs that follow from the physics.
    assert!(masses(&set("rail_compliance", 0.05))[1] < base[1]);
    assert!(masses(&set("tau_off_ms", 0.3))[1] > base[1]);
    assert!(masses(&set("lift_saturation", 0.3))[1] > base[1]);
}

struct HalfArea;
impl GasExtraTerms for HalfArea {
    fn flow_area_factor(&self, _t: f64, _y: &crate::State<6>, _inputs: &GasInputs) -> f64 {
        0.5
    }
}
struct NoTerms;
impl GasExtraTerms for NoTerms {}

#[test]
fn user_slot_terms_enter_the_rhs() {
    let m = paper_model(P9);
    let half = m.clone().with_extra(Arc::new(HalfArea));
    let base = chart(&m, &[2.0, 5.0], &tight(), false).unwrap();
    let c = chart(&half, &[2.0, 5.0], &tight(), false).unwrap();
    // The same motion; only the flow state's share of the error norm changes the steps a little.
    assert!((c[0] - 0.5 * base[0]).abs() < 1e-5 && (c[1] - 0.5 * base[1]).abs() < 1e-5, "{c:?} vs {base:?}");
    // An extra with no terms changes nothing: bit for bit on the numerical path. (User terms
    // keep the closing phase numerical, so against the default closed-form closing it agrees
    // to the integration error only.)
    let none = m.clone().with_extra(Arc::new(NoTerms));
    let numerical = RunConfig { closing: Closing::Numerical, ..tight() };
    assert_eq!(chart(&none, &[2.0, 5.0], &tight(), false).unwrap(), chart(&m, &[2.0, 5.0], &numerical, false).unwrap());
    let with_none = chart(&none, &[2.0, 5.0], &tight(), false).unwrap();
    assert!(with_none.iter().zip(&base).all(|(a, b)| (a - b).abs() < 1e-7), "{with_none:?} vs {base:?}");
}

#[test]
fn sweep_reports_per_item() {
    let d = DimensionlessParams::paper();
    let out = sweep_pressures(&d, &GasEffects::none(), &[8.0 * BAR, -1.0, 10.0 * BAR], &[2.0, 5.0], &RunConfig::default());
    assert_eq!(out.len(), 3);
    assert!(out[1].is_err());
    let c8 = chart(&paper_model(8.0 * BAR), &[2.0, 5.0], &RunConfig::default(), false).unwrap();
    assert_eq!(out[0].as_ref().unwrap(), &c8);
    assert!(out[2].as_ref().unwrap()[1] > c8[1]);
}

#[test]
fn a_cascade_that_never_ends_is_an_error_not_a_hang() {
    let d = DimensionlessParams { xi: 1.0, zeta: 0.0, g4: 0.0, ..DimensionlessParams::paper() };
    let m = GasInjector::new(&d, &GasEffects::none(), P9).unwrap();
    let cfg = RunConfig { closing_horizon_ms: 5.0, ..RunConfig::default() };
    let e = injected_mass_mg(&m, 5.0, &cfg).unwrap_err();
    assert!(e.to_string().contains("closing_horizon_ms") || matches!(e, SolveError::Zeno { .. }), "{e}");
}

/// Issue 12's high-restitution set (xi = 0.969, friction g4 = 1.17): after the pulse the needle
/// bounces on the seat ~300 times, each flight reversing at its apex (friction), shrinking by
/// r = sqrt(xi) sqrt((F - g4) / (F + g4)) = 0.956 per impact. Every method and closing path ends it at its
/// accumulation point: no Zeno error, at rest on the seat.
#[test]
fn a_high_restitution_cascade_ends_at_rest_with_every_method() {
    let mut d = DimensionlessParams::paper();
    d.minus.g2 = 11.8155;
    (d.g3, d.g4, d.xi, d.i_g) = (2.2364, 1.1709, 0.969, 0.646);
    d.scales.omega_n = 1104.5075;
    d.conditions.ambient_pressure = 69168.6209;
    let m = GasInjector::new(&d, &GasEffects::none(), 12.5 * BAR).unwrap();
    let run = |method: Method, closing: Closing| {
        let cfg = RunConfig { closing, ..RunConfig::with_method(method) };
        let inj = simulate(&m, 2.85, &[], &cfg).unwrap_or_else(|e| panic!("{method:?} {closing:?}: {e}"));
        assert_eq!(inj.events.last().map(|e| e.label), Some("rest_seat"), "{method:?} {closing:?}");
        inj.mass_mg
    };
    let reference = run(Method::Dopri5 { rtol: 1e-10, atol: 1e-10 }, Closing::Analytic);
    for method in [Method::Dopri5 { rtol: 1e-8, atol: 1e-8 }, Method::Rodas { rtol: 1e-8, atol: 1e-8 }, Method::Rk4 { dt: 1.0 / 3200.0 }] {
        for closing in [Closing::Analytic, Closing::Numerical] {
            let mass = run(method, closing);
            assert!((mass - reference).abs() < 2e-6, "{method:?} {closing:?}: {mass} vs {reference}");
        }
    }
    // Explicit Euler (its own rest rule: its drift of the landing speed, about a step's worth of
    // deceleration per flight, against the cascade's loss) converges to it with order one.
    let errors: Vec<f64> = [1.0 / 3200.0, 1.0 / 6400.0, 1.0 / 12800.0]
        .iter()
        .map(|&dt| (run(Method::Euler { dt }, Closing::Numerical) - reference).abs())
        .collect();
    assert!(errors[1] < 0.6 * errors[0] && errors[2] < 0.6 * errors[1], "{errors:?}");
}

#[test]
fn a_fixed_step_beyond_the_coils_stability_limit_is_refused_before_the_run() {
    // 500 ohm of source resistance against the coil's 5.4: L/R shrinks 93.6 times, the current's
    // rate is 93.6 / Theta+ = 284 per theta unit; at omega_n = 2 pi 109 Hz a theta unit is
    // 1.46 ms, so RK4 is stable for dt < 2.785 / 284 * 1.46 ms = 0.0143 ms, Euler below 0.0103 ms.
    let d = DimensionlessParams::paper();
    let fx = GasEffects { source_resistance_ohm: 500.0, ..GasEffects::none() };
    let m = GasInjector::new(&d, &fx, P9).unwrap();
    let rate = m.fastest_rate().unwrap();
    assert!((rate - (1.0 + 500.0 / d.scales.resistance) / d.plus.theta).abs() < 1e-9 * rate, "{rate}");
    let limit_ms = 2.785 / rate / m.theta_per_ms();
    for (method, runs) in [(Method::Rk4 { dt: 1.05 * limit_ms }, false), (Method::Rk4 { dt: 0.95 * limit_ms }, true),
                           (Method::Euler { dt: 0.95 * limit_ms }, false)] {
        let r = injected_mass_mg(&m, 2.0, &RunConfig::with_method(method));
        assert_eq!(r.is_ok(), runs, "{method:?}: {r:?}");
        if let Err(e) = r {
            assert!(matches!(e, SolveError::UnstableStep { .. }) && e.to_string().contains("dt = "), "{e}");
        }
    }
    // Without the effect the same steps are far inside the limit.
    assert!(injected_mass_mg(&paper_model(P9), 2.0, &RunConfig::with_method(Method::Rk4 { dt: 1e-2 })).is_ok());
}

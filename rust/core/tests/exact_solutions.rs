//! Integrators and the event layer against exact solutions (issue 2).

use jetcore_core::hybrid::contact::Motion;
use jetcore_core::hybrid::system::NoObserver;
use jetcore_core::testsystems::{Oscillator, OscillatorParams};
use jetcore_core::{integrate, Direction, EventCtx, EventOutcome, Method, Observer, Options, SolveError, State, System};

const G: f64 = 9.81;

/// Records every event.
#[derive(Default)]
struct Log {
    events: Vec<(f64, &'static str, State<2>, State<2>)>,
    max_x: f64,
    min_x: f64,
}
impl Observer<2> for Log {
    fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<2>) {
        for j in 0..=4 {
            let x = dense(t0 + (t1 - t0) * j as f64 / 4.0)[0];
            self.max_x = self.max_x.max(x);
            self.min_x = self.min_x.min(x);
        }
    }
    fn event(&mut self, t: f64, label: &'static str, b: &State<2>, a: &State<2>) {
        self.events.push((t, label, *b, *a));
    }
}

fn harmonic() -> Oscillator {
    Oscillator::new(OscillatorParams { stiffness: 1.0, ..Default::default() }, 1.0, 0.0).unwrap()
}

fn harmonic_error(method: Method) -> f64 {
    let mut sys = harmonic();
    let sol = integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 10.0, method, &Options::default(), &mut NoObserver).unwrap();
    ((sol.y[0] - 10f64.cos()).powi(2) + (sol.y[1] + 10f64.sin()).powi(2)).sqrt()
}

#[test]
fn harmonic_oscillator_dopri5_is_accurate_and_error_falls_with_tolerance() {
    let e6 = harmonic_error(Method::Dopri5 { rtol: 1e-6, atol: 1e-9 });
    let e9 = harmonic_error(Method::Dopri5 { rtol: 1e-9, atol: 1e-12 });
    let e12 = harmonic_error(Method::Dopri5 { rtol: 1e-12, atol: 1e-15 });
    assert!(e6 < 1e-4, "{e6}");
    assert!(e9 < e6 / 50.0, "{e9} vs {e6}");
    assert!(e12 < e9 / 50.0, "{e12} vs {e9}");
    assert!(e12 < 1e-9, "{e12}");
}

#[test]
fn euler_converges_with_order_one_and_rk4_with_order_four() {
    let order = |m: fn(f64) -> Method, dt: f64| (harmonic_error(m(dt)) / harmonic_error(m(dt / 2.0))).log2();
    let p_euler = order(|dt| Method::Euler { dt }, 1e-3);
    let p_rk4 = order(|dt| Method::Rk4 { dt }, 0.05);
    assert!((p_euler - 1.0).abs() < 0.05, "Euler order {p_euler}");
    assert!((p_rk4 - 4.0).abs() < 0.1, "RK4 order {p_rk4}");
}

#[test]
fn dense_output_of_dopri5_and_rodas_is_accurate_between_steps() {
    struct Dense(f64);
    impl Observer<2> for Dense {
        fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<2>) {
            for j in 1..4 {
                let t = t0 + (t1 - t0) * j as f64 / 4.0;
                self.0 = self.0.max((dense(t)[0] - t.cos()).abs());
            }
        }
    }
    // DOPRI5's dense output is of order 4, RODAS's of order 3 (rodas.f's CONTRO).
    for method in [Method::Dopri5 { rtol: 1e-10, atol: 1e-12 }, Method::Rodas { rtol: 1e-10, atol: 1e-12 }] {
        let mut obs = Dense(0.0);
        let mut sys = harmonic();
        integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 10.0, method, &Options::default(), &mut obs).unwrap();
        assert!(obs.0 < 1e-8, "{method:?}: dense error {}", obs.0);
    }
}

fn ball(e: f64, h0: f64) -> Oscillator {
    let p = OscillatorParams { force: -G, lower: Some(0.0), e_lower: e, e_upper: e, rest_speed: 1e-9, ..Default::default() };
    Oscillator::new(p, h0, 0.0).unwrap()
}

fn bounce(method: Method, e: f64, h0: f64, t_end: f64) -> (Log, Oscillator) {
    let mut sys = ball(e, h0);
    let mut log = Log { min_x: h0, max_x: h0, ..Default::default() };
    integrate(&mut sys, 0.0, State::<2>::new(h0, 0.0), t_end, method, &Options::default(), &mut log).unwrap();
    (log, sys)
}

#[test]
fn bouncing_ball_impact_times_apexes_and_rest_match_the_exact_solution() {
    let (h0, e) = (10.0, 0.8);
    let t1 = (2.0 * h0 / G).sqrt();
    let t_rest = t1 * (1.0 + e) / (1.0 - e);
    assert!((t_rest - 12.85).abs() < 0.01);
    for method in [Method::Dopri5 { rtol: 1e-10, atol: 1e-12 }, Method::Rodas { rtol: 1e-10, atol: 1e-12 }, Method::Rk4 { dt: 1e-3 }] {
        let (log, sys) = bounce(method, e, h0, 2.0 * t_rest);
        let impacts: Vec<_> = log.events.iter().filter(|ev| ev.1 == "impact_lower").collect();
        // T_(k+1) = T_k + 2 e^k t1; apex after impact k: e^(2k) h0 -> rebound speed e^k sqrt(2 g h0)
        let mut tk = t1;
        for (k, ev) in impacts.iter().take(20).enumerate() {
            let tol = if method.fixed_step().is_none() { 1e-8 } else { 1e-6 };
            assert!((ev.0 - tk).abs() < tol * (1.0 + k as f64), "impact {k}: {} vs {tk}", ev.0);
            let v_after = ev.3[1];
            let apex = v_after * v_after / (2.0 * G);
            let apex_exact = e.powi(2 * (k as i32 + 1)) * h0;
            assert!((apex - apex_exact).abs() < 1e-6 * h0, "apex {k}: {apex} vs {apex_exact}");
            tk += 2.0 * e.powi(k as i32 + 1) * t1;
        }
        let rest = log.events.iter().find(|ev| ev.1 == "rest_lower").expect("the ball comes to rest");
        // DOPRI5 and RODAS rest when the rebound drops below 1e-9 m/s; a fixed step rests once the flight
        // is shorter than ~20 steps (v+ < 10 dt g), i.e. up to 20 dt / (1 - e) before T_inf.
        let tol = match method.fixed_step() { Some(dt) => 20.0 * dt / (1.0 - e), None => 1e-6 * t_rest };
        assert!(rest.0 <= t_rest + 1e-9 && t_rest - rest.0 < tol, "rest at {} vs {t_rest}", rest.0);
        assert_eq!(sys.contact.motion, Motion::Resting(jetcore_core::hybrid::contact::Stop::Lower));
        assert!(log.min_x >= -1e-12, "fell through the floor: {}", log.min_x);
        assert!(log.max_x <= h0 + 1e-9);
    }
}

#[test]
fn energy_never_grows_across_an_impact() {
    for method in [Method::Dopri5 { rtol: 1e-8, atol: 1e-10 }, Method::Rodas { rtol: 1e-8, atol: 1e-10 }] {
        let (log, sys) = bounce(method, 0.9, 3.0, 20.0);
        assert!(log.events.len() > 20);
        for ev in &log.events {
            assert!(sys.energy(&ev.3) <= sys.energy(&ev.2) + 1e-12, "{ev:?}");
        }
    }
}

#[test]
fn coulomb_block_stops_at_the_analytic_time_and_place_and_stays_stuck() {
    // m x'' = -mu m g sign(v), v0 = 3: stops at t = v0/(mu g) at x = v0^2 / (2 mu g).
    let mu_g = 2.0;
    let p = OscillatorParams { friction: mu_g, ..Default::default() };
    for method in [Method::Dopri5 { rtol: 1e-10, atol: 1e-12 }, Method::Rodas { rtol: 1e-10, atol: 1e-12 }, Method::Euler { dt: 1e-3 }, Method::Rk4 { dt: 1e-2 }] {
        let mut sys = Oscillator::new(p, 0.0, 3.0).unwrap();
        let mut log = Log::default();
        let sol = integrate(&mut sys, 0.0, State::<2>::new(0.0, 3.0), 10.0, method, &Options::default(), &mut log).unwrap();
        assert_eq!(log.events.len(), 1, "{:?}", log.events);
        let (ts, label, ..) = log.events[0];
        assert_eq!(label, "stick");
        let tol = if let Method::Euler { .. } = method { 1e-9 } else { 1e-9 };
        assert!((ts - 1.5).abs() < tol, "stick at {ts}");
        // Euler on a constant deceleration is exact in v, first order in x.
        let xtol = if let Method::Euler { dt } = method { 3.0 * dt } else { 1e-9 };
        assert!((sol.y[0] - 2.25).abs() < xtol, "x = {}", sol.y[0]);
        assert_eq!(sol.y[1], 0.0);
        assert_eq!(sys.contact.motion, Motion::Stuck);
    }
}

#[test]
fn spring_block_with_coulomb_friction_loses_two_f_over_k_per_half_cycle() {
    // m = k = 1, F = 0.1, x0 = 1.05: turning points 1.05, -0.85, 0.65, -0.45, 0.25, -0.05 (stuck there).
    let p = OscillatorParams { stiffness: 1.0, friction: 0.1, ..Default::default() };
    for method in [Method::Dopri5 { rtol: 1e-10, atol: 1e-12 }, Method::Rodas { rtol: 1e-10, atol: 1e-12 }] {
        let mut sys = Oscillator::new(p, 1.05, 0.0).unwrap();
        let mut log = Log::default();
        let sol = integrate(&mut sys, 0.0, State::<2>::new(1.05, 0.0), 40.0, method, &Options::default(), &mut log).unwrap();
        let turns: Vec<f64> = log.events.iter().map(|ev| ev.3[0]).collect();
        let expected = [-0.85, 0.65, -0.45, 0.25, -0.05];
        assert_eq!(turns.len(), expected.len(), "{method:?}: {:?}", log.events);
        for (k, (a, b)) in turns.iter().zip(expected).enumerate() {
            assert!((a - b).abs() < 1e-8, "{method:?}: turn {k}: {a} vs {b}");
            // each half cycle lasts exactly pi
            assert!((log.events[k].0 - std::f64::consts::PI * (k + 1) as f64).abs() < 1e-8);
        }
        assert_eq!(log.events.last().unwrap().1, "stick");
        assert!((sol.y[0] + 0.05).abs() < 1e-8);
    }
}

/// A system with one state-free clock and a user event function g(t), for event-layer tests.
struct Clock<F: Fn(f64, &State<2>) -> f64> {
    g: F,
    dir: Direction,
    fired: Vec<f64>,
    time_event: Option<f64>,
}
impl<F: Fn(f64, &State<2>) -> f64> System<2> for Clock<F> {
    fn rhs(&self, _t: f64, y: &State<2>) -> State<2> {
        State::<2>::new(y[1], -y[0]) // harmonic: x = cos t
    }
    fn n_events(&self) -> usize {
        1
    }
    fn event(&self, _k: usize, t: f64, y: &State<2>) -> (f64, Direction) {
        ((self.g)(t, y), self.dir)
    }
    fn apply_event(&mut self, _k: usize, t: f64, _y: &mut State<2>, _c: &EventCtx) -> EventOutcome {
        self.fired.push(t);
        EventOutcome::go("crossing")
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        self.time_event.filter(|&te| te > t)
    }
    fn apply_time_event(&mut self, t: f64, _y: &mut State<2>, _c: &EventCtx) -> EventOutcome {
        self.fired.push(-t);
        EventOutcome::go("time")
    }
}

#[test]
fn two_crossings_inside_one_large_step_are_both_found() {
    // x = cos t exceeds 0.999 only for |t - 2 pi| < 0.0447: the RK4 step [6.0, 6.5] spans both
    // crossings while g < 0 at both its ends.
    let run = |samples: usize| {
        let mut sys = Clock { g: |_t, y: &State<2>| y[0] - 0.999, dir: Direction::Either, fired: vec![], time_event: None };
        let opts = Options { event_samples: samples, ..Options::default() };
        integrate(&mut sys, 6.0, State::<2>::new(6f64.cos(), -6f64.sin()), 6.5, Method::Rk4 { dt: 0.5 }, &opts, &mut NoObserver).unwrap();
        sys.fired
    };
    let half = 0.999f64.acos();
    let tp = 2.0 * std::f64::consts::PI;
    // Sampling only the step ends (as scipy, diffrax and SUNDIALS do) misses both.
    assert!(run(0).is_empty());
    let fired = run(10);
    assert_eq!(fired.len(), 2, "{fired:?}");
    // The crossings are those of RK4's own interpolant (Hermite cubic, ~1e-4 off at dt = 0.5).
    assert!((fired[0] - (tp - half)).abs() < 5e-3 && (fired[1] - (tp + half)).abs() < 5e-3, "{fired:?}");
    // Exact root location on the same run with DOPRI5 and with RODAS (on its dense output):
    for method in [Method::Dopri5 { rtol: 1e-12, atol: 1e-14 }, Method::Rodas { rtol: 1e-12, atol: 1e-14 }] {
        let mut sys = Clock { g: |_t, y: &State<2>| y[0] - 0.999, dir: Direction::Either, fired: vec![], time_event: None };
        integrate(&mut sys, 0.3, State::<2>::new(0.3f64.cos(), -0.3f64.sin()), 7.3, method, &Options::default(), &mut NoObserver).unwrap();
        assert_eq!(sys.fired.len(), 2, "{method:?}");
        assert!((sys.fired[0] - (tp - half)).abs() < 1e-9 && (sys.fired[1] - (tp + half)).abs() < 1e-9, "{method:?}: {:?}", sys.fired);
    }
}

#[test]
fn an_event_on_a_step_boundary_fires_once() {
    let mut sys = Clock { g: |t, _y: &State<2>| 1.0 - t, dir: Direction::Falling, fired: vec![], time_event: None };
    integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 3.0, Method::Euler { dt: 0.25 }, &Options::default(), &mut NoObserver).unwrap();
    assert_eq!(sys.fired.len(), 1, "{:?}", sys.fired);
    assert!((sys.fired[0] - 1.0).abs() < 1e-11);
}

#[test]
fn an_event_at_t0_fires_when_moving_through_zero_and_not_when_leaving_it() {
    // A ball on the floor moving down bounces at once; moving up it does not.
    let p = OscillatorParams { force: -G, lower: Some(0.0), e_lower: 0.5, ..Default::default() };
    for method in [Method::Dopri5 { rtol: 1e-10, atol: 1e-12 }, Method::Rodas { rtol: 1e-10, atol: 1e-12 }] {
        let mut down = Oscillator::new(p, 0.0, -2.0).unwrap();
        let mut log = Log::default();
        integrate(&mut down, 0.0, State::<2>::new(0.0, -2.0), 0.1, method, &Options::default(), &mut log).unwrap();
        assert_eq!(log.events[0].0, 0.0);
        assert_eq!(log.events[0].3[1], 1.0);
        let mut up = Oscillator::new(p, 0.0, 2.0).unwrap();
        let mut log = Log::default();
        integrate(&mut up, 0.0, State::<2>::new(0.0, 2.0), 0.3, method, &Options::default(), &mut log).unwrap();
        assert!(log.events.is_empty(), "{method:?}: {:?}", log.events);
    }
}

#[test]
fn time_events_are_hit_exactly() {
    let te = 1.0 / 3.0;
    for method in [Method::Dopri5 { rtol: 1e-6, atol: 1e-9 }, Method::Rodas { rtol: 1e-6, atol: 1e-9 }] {
        let mut sys = Clock { g: |_t, _y: &State<2>| 1.0, dir: Direction::Falling, fired: vec![], time_event: Some(te) };
        integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 1.0, method, &Options::default(), &mut NoObserver).unwrap();
        assert_eq!(sys.fired, vec![-te]);
    }
    let mut sys = Clock { g: |_t, _y: &State<2>| 1.0, dir: Direction::Falling, fired: vec![], time_event: Some(te) };
    integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 1.0, Method::Euler { dt: 0.1 }, &Options::default(), &mut NoObserver).unwrap();
    assert_eq!(sys.fired, vec![-te]);
}

#[test]
fn a_cascade_without_a_rest_rule_ends_at_its_accumulation_point() {
    // rest_speed = 0: the cascade runs until the first leg of the next flight is shorter than one
    // instant of the driver (1e3 event resolutions of 1e-12 x the run's span); the rest of it is summed in
    // closed form (paper 001 eq. 12: flights shrink by e per impact), and the ball rests at the
    // impact that begins it, the accumulation point T_inf = t1 (1 + e) / (1 - e) that far ahead.
    for e in [0.5, 0.9, 0.99] {
        let p = OscillatorParams { force: -G, lower: Some(0.0), e_lower: e, rest_speed: 0.0, ..Default::default() };
        for method in [Method::Dopri5 { rtol: 1e-10, atol: 1e-12 }, Method::Rodas { rtol: 1e-10, atol: 1e-12 }, Method::Rk4 { dt: 1e-3 }] {
            let mut sys = Oscillator::new(p, 1.0, 0.0).unwrap();
            let mut log = Log { min_x: 1.0, max_x: 1.0, ..Default::default() };
            let t_inf = (2.0 / G).sqrt() * (1.0 + e) / (1.0 - e);
            integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 2.0 * t_inf, method, &Options::default(), &mut log).unwrap();
            let rest = log.events.iter().find(|ev| ev.1 == "rest_lower").expect("rests");
            let c = sys.contact.cascade.expect("the rest of the cascade is summed");
            let t_acc = rest.0 + c.duration;
            // The summed tail is exact (hybrid::contact's tests: 1e-12); what is integrated is
            // not quite: each impact is located up to one event resolution (1e-12 x the span) early,
            // which shortens that flight and, through the slower rebound, the rest of the
            // cascade: up to (1 + e) / (1 - e) resolutions per impact.
            let impacts = log.events.iter().filter(|ev| ev.1 == "impact_lower").count() as f64;
            let tol = (impacts + 1.0) * 1e-12 * 2.0 * t_inf * (1.0 + e) / (1.0 - e);
            assert!((t_acc - t_inf).abs() < tol, "{method:?}, e = {e}: {t_acc} vs {t_inf} ({:e})", t_acc - t_inf);
            assert!(c.ratio == e, "{}", c.ratio);
            assert!(log.min_x >= -1e-15, "{method:?}: {}", log.min_x);
            assert_eq!(sys.contact.motion, Motion::Resting(jetcore_core::hybrid::contact::Stop::Lower));
        }
    }
}

/// Two modes whose event functions hand the same zero back and forth: every reset makes the
/// other mode's function due at the same instant, for ever.
struct PingPong {
    mode: usize,
}
impl System<2> for PingPong {
    fn rhs(&self, _t: f64, _y: &State<2>) -> State<2> {
        State::<2>::new(-1.0, 0.0)
    }
    fn n_events(&self) -> usize {
        1 + self.mode
    }
    fn event(&self, k: usize, _t: f64, y: &State<2>) -> (f64, Direction) {
        if k == self.mode { (y[0], Direction::Falling) } else { (1.0, Direction::Falling) }
    }
    fn apply_event(&mut self, _k: usize, _t: f64, y: &mut State<2>, _c: &EventCtx) -> EventOutcome {
        self.mode = 1 - self.mode;
        y[0] = 0.0;
        EventOutcome::go("toggle")
    }
}

#[test]
fn too_many_events_at_one_instant_is_a_zeno_error_not_a_hang() {
    for method in [Method::Dopri5 { rtol: 1e-8, atol: 1e-10 }, Method::Rodas { rtol: 1e-8, atol: 1e-10 }] {
        let mut sys = PingPong { mode: 0 };
        let r = integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 10.0, method, &Options::default(), &mut NoObserver);
        match r {
            Err(SolveError::Zeno { t, count, .. }) => {
                assert!((t - 1.0).abs() < 1e-9);
                assert!(count > Options::default().max_events_per_instant);
            }
            other => panic!("expected a Zeno error with {method:?}, got {other:?}"),
        }
    }
}

#[test]
fn bad_input_is_an_error() {
    let mut sys = harmonic();
    let y = State::<2>::new(1.0, 0.0);
    for m in [Method::Euler { dt: -1.0 }, Method::Rk4 { dt: f64::NAN }, Method::Dopri5 { rtol: -1e-6, atol: 0.0 }, Method::Dopri5 { rtol: 1e-6, atol: f64::NAN }] {
        assert!(matches!(integrate(&mut sys, 0.0, y, 1.0, m, &Options::default(), &mut NoObserver), Err(SolveError::InvalidInput(_))), "{m:?}");
    }
    let m = Method::Dopri5 { rtol: 1e-6, atol: 1e-9 };
    assert!(integrate(&mut sys, 0.0, State::<2>::new(f64::NAN, 0.0), 1.0, m, &Options::default(), &mut NoObserver).is_err());
    assert!(integrate(&mut sys, 1.0, y, 0.0, m, &Options::default(), &mut NoObserver).is_err());
    assert!(Oscillator::new(OscillatorParams { e_lower: 1.5, ..Default::default() }, 0.0, 0.0).is_err());
}

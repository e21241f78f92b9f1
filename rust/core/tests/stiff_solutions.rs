//! RODAS (the L-stable Rosenbrock method) against exact solutions of stiff problems, against a
//! tight-tolerance reference on van der Pol, and inside the event layer (events, resets,
//! restarts) on stiff problems.

use jetcore_core::hybrid::contact::{Motion, Stop};
use jetcore_core::hybrid::system::NoObserver;
use jetcore_core::testsystems::{Oscillator, OscillatorParams};
use jetcore_core::{integrate, EventCtx, EventOutcome, Method, Observer, Options, SolveError, State, Stats, System};

fn rodas(rtol: f64) -> Method {
    Method::Rodas { rtol, atol: rtol }
}

/// Prothero-Robinson: y' = -lambda (y - g(t)) + g'(t), g = sin; y(0) = g(0) gives y = g exactly,
/// and every other solution relaxes onto it at the rate lambda.
struct ProtheroRobinson {
    lambda: f64,
}
impl System<1> for ProtheroRobinson {
    fn rhs(&self, t: f64, y: &State<1>) -> State<1> {
        State::<1>::new(-self.lambda * (y[0] - t.sin()) + t.cos())
    }
}

fn prothero_robinson(lambda: f64, rtol: f64) -> (f64, Stats) {
    let mut sys = ProtheroRobinson { lambda };
    let sol = integrate(&mut sys, 0.0, State::<1>::new(0.0), 10.0, rodas(rtol), &Options::default(), &mut NoObserver).unwrap();
    ((sol.y[0] - 10f64.sin()).abs(), sol.stats)
}

#[test]
fn prothero_robinson_is_solved_within_tolerance_with_a_step_count_independent_of_lambda() {
    for rtol in [1e-6, 1e-8] {
        let mut steps = Vec::new();
        for lambda in [1e1, 1e2, 1e3, 1e4, 1e5, 1e6] {
            let (err, stats) = prothero_robinson(lambda, rtol);
            assert!(err < 10.0 * rtol, "lambda {lambda}, rtol {rtol}: error {err}");
            steps.push(stats.n_accepted);
        }
        // The step count is bounded uniformly in lambda, where an explicit method's grows like
        // lambda t_end / 3.3 (3e6 steps at lambda = 1e6): from lambda = 1e4 on it only falls. It
        // peaks in between, where h lambda ~ 1-100: there Rosenbrock methods lose order on this
        // problem (stage order 1; HW II sec. IV.15), a known price, not a stability limit.
        assert!(steps[3..].windows(2).all(|w| w[1] <= w[0]), "rtol {rtol}: steps {steps:?} grow with lambda");
        assert!(steps.iter().all(|&n| n < 5000), "rtol {rtol}: steps {steps:?}");
    }
}

/// y' = A y, A = [[-lambda, lambda - 1], [0, -1]]: y1 = e^-t + c e^(-lambda t), y2 = e^-t.
struct StiffLinear {
    lambda: f64,
}
impl System<2> for StiffLinear {
    fn rhs(&self, _t: f64, y: &State<2>) -> State<2> {
        State::<2>::new(-self.lambda * y[0] + (self.lambda - 1.0) * y[1], -y[1])
    }
}

#[test]
fn a_stiff_linear_system_follows_its_exact_solution_through_the_transient() {
    struct MaxError {
        lambda: f64,
        c: f64,
        err: f64,
    }
    impl Observer<2> for MaxError {
        fn step(&mut self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> State<2>) {
            for j in 0..=4 {
                let t = t0 + (t1 - t0) * j as f64 / 4.0;
                let y = dense(t);
                let exact = State::<2>::new((-t).exp() + self.c * (-self.lambda * t).exp(), (-t).exp());
                self.err = self.err.max((y - exact).amax());
            }
        }
    }
    for lambda in [1e3, 1e6] {
        let c = 0.5;
        let mut obs = MaxError { lambda, c, err: 0.0 };
        let mut sys = StiffLinear { lambda };
        let sol = integrate(&mut sys, 0.0, State::<2>::new(1.0 + c, 1.0), 10.0, rodas(1e-8), &Options::default(), &mut obs).unwrap();
        // Steps and dense output alike stay within the tolerance of the exact solution.
        assert!(obs.err < 1e-7, "lambda {lambda}: max error {}", obs.err);
        assert!(sol.stats.n_accepted < 300, "lambda {lambda}: {:?}", sol.stats);
        assert_eq!(sol.stats.n_jac, sol.stats.n_accepted, "one Jacobian per step");
    }
}

fn harmonic() -> Oscillator {
    Oscillator::new(OscillatorParams { stiffness: 1.0, ..Default::default() }, 1.0, 0.0).unwrap()
}

#[test]
fn rodas_is_of_order_four_on_a_smooth_problem() {
    // Global error against the number of steps as the tolerance falls: err ~ n^-4.
    let run = |rtol: f64| {
        let mut sys = harmonic();
        let sol = integrate(&mut sys, 0.0, State::<2>::new(1.0, 0.0), 10.0, rodas(rtol), &Options::default(), &mut NoObserver).unwrap();
        let err = ((sol.y[0] - 10f64.cos()).powi(2) + (sol.y[1] + 10f64.sin()).powi(2)).sqrt();
        (err, sol.stats.n_accepted as f64)
    };
    let (e1, n1) = run(1e-6);
    let (e2, n2) = run(1e-10);
    let order = (e1 / e2).ln() / (n2 / n1).ln();
    assert!((3.5..4.8).contains(&order), "order {order}: {e1} in {n1} steps, {e2} in {n2} steps");
    // Halving rtol roughly halves the error (the solution is the higher-order one).
    let (e3, _) = run(5e-11);
    assert!(e3 < 0.8 * e2 && e3 > 0.2 * e2, "{e3} vs {e2}");
    assert!(e2 < 1e-8, "{e2}");
}

/// van der Pol with mu = 1000: y1' = y2, y2' = mu (1 - y1^2) y2 - y1.
struct VanDerPol {
    mu: f64,
}
impl System<2> for VanDerPol {
    fn rhs(&self, _t: f64, y: &State<2>) -> State<2> {
        State::<2>::new(y[1], self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0])
    }
}

#[test]
fn van_der_pol_mu_1000_matches_a_tight_reference_in_a_fraction_of_the_steps() {
    let t_end = 2000.0; // after the first relaxation jump (at ~807), in the slow phase
    let y0 = State::<2>::new(2.0, 0.0);
    let run = |m: Method| integrate(&mut VanDerPol { mu: 1000.0 }, 0.0, y0, t_end, m, &Options::default(), &mut NoObserver).unwrap();
    let reference = run(Method::Dopri5 { rtol: 1e-12, atol: 1e-12 });
    assert!(reference.stats.n_accepted > 1_000_000, "{:?}", reference.stats);
    for (rtol, tol) in [(1e-6, 1e-4), (1e-8, 1e-6)] {
        let sol = run(rodas(rtol));
        let err = (sol.y - reference.y).amax();
        assert!(err < tol, "rtol {rtol}: {:?} vs {:?} ({err})", sol.y, reference.y);
        assert!(sol.stats.n_accepted < 3000, "rtol {rtol}: {:?}", sol.stats);
    }
}

/// A ball falling through a very viscous medium (damping rate 1e5 / s) onto a floor: the velocity
/// relaxes at once to the terminal speed g / gamma and the ball creeps down; x(t) = h0 - (g /
/// gamma) t + (g / gamma^2) (1 - e^(-gamma t)). The impact is slower than the rest speed: it rests.
#[test]
fn a_stiff_damped_ball_hits_the_floor_at_the_exact_time_and_rests() {
    let (g, gamma, h0) = (9.81, 1e5, 1e-3);
    let p = OscillatorParams { damping: gamma, force: -g, lower: Some(0.0), e_lower: 0.5, rest_speed: 1e-3, ..Default::default() };
    let x = |t: f64| h0 - g / gamma * t + g / (gamma * gamma) * (1.0 - (-gamma * t).exp());
    // The impact time by Newton on the exact solution (x' = -(g / gamma)(1 - e^(-gamma t))).
    let mut t_hit = h0 * gamma / g;
    for _ in 0..50 {
        t_hit -= x(t_hit) / (-(g / gamma) * (1.0 - (-gamma * t_hit).exp()));
    }
    #[derive(Default)]
    struct Events(Vec<(f64, &'static str)>);
    impl Observer<2> for Events {
        fn event(&mut self, t: f64, label: &'static str, _b: &State<2>, _a: &State<2>) {
            self.0.push((t, label));
        }
    }
    let mut sys = Oscillator::new(p, h0, 0.0).unwrap();
    let mut log = Events::default();
    let sol = integrate(&mut sys, 0.0, State::<2>::new(h0, 0.0), 2.0 * t_hit, rodas(1e-8), &Options::default(), &mut log).unwrap();
    assert_eq!(log.0.len(), 1, "{:?}", log.0);
    let (t_ev, label) = log.0[0];
    assert_eq!(label, "rest_lower");
    assert!((t_ev - t_hit).abs() < 1e-8 * t_hit, "impact at {t_ev} vs {t_hit}");
    assert_eq!(sys.contact.motion, Motion::Resting(Stop::Lower));
    assert_eq!((sol.y[0], sol.y[1]), (0.0, 0.0));
    // Explicit DOPRI5 would need ~gamma t / 3.3 = 3e5 steps here.
    assert!(sol.stats.n_accepted < 300, "{:?}", sol.stats);
}

/// Prothero-Robinson whose stiffness jumps from 1 to 1e6 at a time event (a reset): the restart
/// must bring a fresh Jacobian and a fresh step (with the old Jacobian the method would be
/// explicit for the new stiff mode and shrink to the stability limit or fail).
struct SwitchedStiffness {
    lambda: f64,
    at: f64,
}
impl System<1> for SwitchedStiffness {
    fn rhs(&self, t: f64, y: &State<1>) -> State<1> {
        State::<1>::new(-self.lambda * (y[0] - t.sin()) + t.cos())
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        (t < self.at).then_some(self.at)
    }
    fn apply_time_event(&mut self, _t: f64, y: &mut State<1>, _c: &EventCtx) -> EventOutcome {
        self.lambda = 1e6;
        y[0] += 1e-3; // a jump that the stiff mode then damps at once
        EventOutcome::go("stiffen")
    }
}

#[test]
fn a_reset_restarts_rodas_with_a_fresh_jacobian_and_step() {
    let mut sys = SwitchedStiffness { lambda: 1.0, at: 3.0 };
    let sol = integrate(&mut sys, 0.0, State::<1>::new(0.0), 10.0, rodas(1e-8), &Options::default(), &mut NoObserver).unwrap();
    assert!((sol.y[0] - 10f64.sin()).abs() < 1e-7, "{}", sol.y[0]);
    assert!(sol.stats.n_events == 1 && sol.stats.n_accepted < 400, "{:?}", sol.stats);
    assert!(sol.stats.n_jac == sol.stats.n_accepted && sol.stats.n_lu >= sol.stats.n_steps, "{:?}", sol.stats);
}

#[test]
fn rodas_tolerances_are_checked_like_dopri5s() {
    let mut sys = harmonic();
    let y = State::<2>::new(1.0, 0.0);
    for m in [Method::Rodas { rtol: -1e-6, atol: 0.0 }, Method::Rodas { rtol: 1e-6, atol: f64::NAN }, Method::Rodas { rtol: 1e-16, atol: 1e-9 }] {
        assert!(matches!(integrate(&mut sys, 0.0, y, 1.0, m, &Options::default(), &mut NoObserver), Err(SolveError::InvalidInput(_))), "{m:?}");
    }
    assert_eq!(Method::from_name("RODAS", 1e-6, 1e-9, 0.0).unwrap(), Method::Rodas { rtol: 1e-6, atol: 1e-9 });
    assert!(Method::NAMES.contains(&"rodas"));
    assert!(Method::Rodas { rtol: 0.5, atol: 1e-9 }.check_limits().is_err());
    assert!(Method::Rodas { rtol: 1e-6, atol: 1e-9 }.check_limits().is_ok());
    assert_eq!(Method::Rodas { rtol: 1e-6, atol: 1e-9 }.fixed_step(), None);
}

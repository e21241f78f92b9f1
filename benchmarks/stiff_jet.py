"""Benchmark: RODAS (L-stable Rosenbrock, ``integrator="rodas"``) against DOPRI5 on the jet
injector, where the regularised friction (paper 000 eq. 5) makes the model stiff whenever the
piston is inside the regularisation band |v| < v_e, and on the gas injector (a check that it
runs and that its events and masses agree).

    python benchmarks/stiff_jet.py                  # every table, 5 timed runs each
    python benchmarks/stiff_jet.py --repeat 9 --no-gas

Jet shots: steps of 200, 304 and 400 V for 25 ms, run to 30 ms, at the spec defaults and at the
stiff parameter set of a diagnosis (preload 44.8 N, C_VF 0.03, C_CFF 0, C_BF 1.11, C_TA 0.23),
and with a short eddy-current lag (tau_eddy 1e-4 ms, a linear stiff time constant), each with
both methods at rtol 1e-6 and 1e-8 (atol the model's default, 1e-3 rtol). Per run: the median
wall time, accepted steps, right-hand-side evaluations (those of RODAS's finite-difference
Jacobians included), and the largest difference of coil and piston positions from a DOPRI5
reference at rtol = atol = 1e-12 on dense samples every 0.01 ms (the default atol 1e-15 is too
tight for the reference: DOPRI5 and RODAS both stall where the pressure reaches zero after the
pulse, where the right-hand side switches to its P = 0 hold). The ratio column is RODAS time /
DOPRI5 time in the same run (below 1: RODAS is faster).

A jet prediction: 3 step experiments (200, 304, 400 V), coil and piston position every 0.1 ms to
30 ms (1806 observations, the size of a three-step jet diagnosis), for 9 parameter sets (a
finite-difference Jacobian of 8 free parameters), serial, both methods at rtol 1e-6 and 1e-8.

``--friction``: the jet's friction law, by default 'regularized-full' (eq. 5's band integrated
in full, where it is stiff: the tables of docs/numerics.md "Stiffness" were measured so, before
the creep reduction); 'regularized' is the default creep reduction (benchmarks/creep_jet.py).

Timings depend on the machine and its load (methods are interleaved so that both see the same).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from jetcore import _core
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector

STIFF = dict(preload_force_N=44.8, viscous_friction_N_s_m=0.03, coulomb_pressure_coeff_m2=0.0,
             breakaway_ratio=1.11, stribeck_coeff_s_m=0.23)
SETS = {"defaults": {}, "stiff friction": STIFF, "eddy lag 1e-4 ms": {"tau_eddy_ms": 1e-4}}
VOLTAGES = (200.0, 304.0, 400.0)
DURATION_MS, T_END_MS = 25.0, 30.0
METHODS = ("dopri5", "rodas")
RTOLS = (1e-6, 1e-8)
REFERENCE = dict(integrator="dopri5", rtol=1e-12, atol=1e-12)


def timings(fns: dict, repeat: int) -> dict:
    """Seconds of each of `repeat` runs of each function (after a warm-up), the functions
    interleaved round by round so that all see the same machine load."""
    secs = {k: [] for k in fns}
    for f in fns.values():
        f()  # warm-up
    for _ in range(repeat):
        for k, f in fns.items():
            t0 = time.perf_counter()
            f()
            secs[k].append(time.perf_counter() - t0)
    return secs


def timed(fns: dict, repeat: int) -> dict:
    """Median seconds of each function (:func:`timings`)."""
    return {k: statistics.median(v) for k, v in timings(fns, repeat).items()}


def shots(repeat: int, friction: str) -> None:
    samples = np.arange(0.0, T_END_MS, 0.01)
    print("jet shots: 25 ms step, t_end 30 ms; time [ms] (median), accepted steps, f evaluations, "
          "max |position - reference| [mm]")
    print(f"{'set':<18} {'V':>4} {'rtol':>6} | {'dopri5 ms':>9} {'steps':>6} {'n_f':>7} {'diff mm':>8} | "
          f"{'rodas ms':>9} {'steps':>6} {'n_f':>7} {'diff mm':>8} | {'ratio':>5}")
    for name, params in SETS.items():
        model = JetInjector.default().with_params(**params) if params else JetInjector.default()
        for volts in VOLTAGES:
            run = lambda **kw: model.simulate(volts, DURATION_MS, t_end_ms=T_END_MS,  # noqa: E731
                                              sample_times_ms=samples, friction=friction, **kw)
            ref = run(**REFERENCE)
            for rtol in RTOLS:
                fns = {m: (lambda m=m: run(integrator=m, rtol=rtol)) for m in METHODS}
                secs = timed(fns, repeat)
                cols = []
                for m in METHODS:
                    r = fns[m]()
                    diff = max(np.max(np.abs(r.coil_position_mm - ref.coil_position_mm)),
                               np.max(np.abs(r.tip_position_mm - ref.tip_position_mm)))
                    cols.append(f"{secs[m] * 1e3:9.2f} {r.stats['n_accepted']:6d} {r.stats['n_rhs']:7d} {diff:8.1e}")
                print(f"{name:<18} {volts:4.0f} {rtol:6.0e} | {cols[0]} | {cols[1]} | "
                      f"{secs['rodas'] / secs['dopri5']:5.2f}")


def prediction(repeat: int, friction: str) -> None:
    obs_t = np.round(np.arange(0.0, T_END_MS + 1e-9, 0.1), 6)
    experiments = [{"step_voltage_V": v, "step_duration_ms": DURATION_MS, "t_end_ms": T_END_MS,
                    "observations": [(q, float(t)) for q in ("coil_position", "piston_position") for t in obs_t]}
                   for v in VOLTAGES]
    n_obs = sum(len(e["observations"]) for e in experiments)
    print(f"\njet predict: 3 experiments, {n_obs} observations, 9 parameter sets, serial; time [ms] (median), "
          "max |prediction - reference| [mm]")
    for name, params in SETS.items():
        base = JetInjector.default().with_params(**params) if params else JetInjector.default()
        sets = [base.with_params(preload_force_N=base.value_of("preload_force_N") * (1.0 + 1e-3 * k)).all_params()
                for k in range(9)]
        predict = lambda **kw: _core.jet_predict(sets, experiments, parallel=False, friction=friction,  # noqa: E731
                                                 **kw)[0]
        ref = predict(**REFERENCE)
        for rtol in RTOLS:
            fns = {m: (lambda m=m: predict(integrator=m, rtol=rtol)) for m in METHODS}
            secs = timed(fns, repeat)
            diffs = {m: float(np.max(np.abs(fns[m]() - ref))) for m in METHODS}
            print(f"  {name:<18} rtol {rtol:.0e}: dopri5 {secs['dopri5'] * 1e3:8.1f} ms ({diffs['dopri5']:.1e} mm), "
                  f"rodas {secs['rodas'] * 1e3:8.1f} ms ({diffs['rodas']:.1e} mm), ratio {secs['rodas'] / secs['dopri5']:.2f}")


def gas(repeat: int) -> None:
    inj = GasInjector.paper()
    pulses = np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 6)
    print("\ngas injector (a check, not the target): 101-point chart at 9 bar, rtol 1e-8, closing phase "
          "in closed form (the default) and integrated")
    for closing in ("auto", "numerical"):
        fns = {m: (lambda m=m: inj.chart(pulses, 9.0, integrator=m, rtol=1e-8, closing=closing)) for m in METHODS}
        secs = timed(fns, repeat)
        masses = {m: fns[m]() for m in METHODS}
        tight = inj.chart(pulses, 9.0, integrator="dopri5", rtol=1e-12, closing=closing)
        print(f"  closing {closing:<9}: dopri5 {secs['dopri5'] * 1e3:7.2f} ms (max |dm| vs rtol 1e-12: "
              f"{np.max(np.abs(masses['dopri5'] - tight)):.1e} mg), rodas {secs['rodas'] * 1e3:7.2f} ms "
              f"({np.max(np.abs(masses['rodas'] - tight)):.1e} mg), ratio {secs['rodas'] / secs['dopri5']:.2f}")
    for t_inj in (1.2, 2.0, 4.0):
        runs = {m: inj.simulate(t_inj, 9.0, integrator=m, rtol=1e-10, closing="numerical") for m in METHODS}
        labels = {m: list(runs[m].events["label"]) for m in METHODS}
        times = {m: np.asarray(runs[m].events["t_ms"]) for m in METHODS}
        same = labels["dopri5"] == labels["rodas"]
        dt = float(np.max(np.abs(times["dopri5"] - times["rodas"]))) if same else float("nan")
        print(f"  {t_inj:.1f} ms pulse, closing integrated, rtol 1e-10: {len(labels['rodas'])} events, same sequence: "
              f"{same}, max |event time difference| {dt:.1e} ms, mass difference "
              f"{abs(runs['dopri5'].injected_mass_mg - runs['rodas'].injected_mass_mg):.1e} mg")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed runs per method (median)")
    ap.add_argument("--no-gas", action="store_true", help="skip the gas-injector check")
    ap.add_argument("--friction", default="regularized-full", choices=["regularized-full", "regularized"],
                    help="the jet's friction law (default: eq. 5's band in full)")
    a = ap.parse_args(argv)
    shots(a.repeat, a.friction)
    prediction(a.repeat, a.friction)
    if not a.no_gas:
        gas(a.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

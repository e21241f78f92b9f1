"""Benchmark: the jet's creep reduction (friction='regularized', the creeping piston on its slow
manifold where eq. 5's band is stiff) against the full band (friction='regularized-full').

    python benchmarks/creep_jet.py                      # every table
    python benchmarks/creep_jet.py --sets 24 --seed 7   # the accuracy study's size

Shots: a 304 V step for 25 ms run to 30 ms at rtol = atol = 1e-8, at the spec defaults and at
the stiff friction set diagnosis fits wander into (preload 18 N, C_CFF 5.6e-6 m^2, C_VF 3.2 N s/m,
C_TA 2 s/m): steps, rejected steps, f evaluations, events, and the fastest and the median wall
time (both laws interleaved round by round; the machine's load shows in the medians).

Prediction: 3 step experiments (200, 304, 400 V for 25 ms), coil and piston position every
0.1 ms to 30 ms, one parameter set, serial, the fit's integrator (DOPRI5 at rtol 1e-8): the time
a diagnosis pays per model.

Accuracy: random parameter sets, every physical parameter drawn from its plausible range
(``jetcore params jet``; log-uniform over wide positive ranges), the 304 V shot sampled every
0.01 ms: the largest coil / piston position difference between the reduction and the full band,
both at rtol = atol = 1e-11, next to the full band's own change from rtol 1e-11 to 1e-10 (large
where a growing Stribeck oscillation makes the trajectory sensitive), m_p / c at P = 0 and the
steps and times of both laws at rtol 1e-8.
"""

from __future__ import annotations

import argparse
import math
import statistics

import numpy as np
from stiff_jet import timings  # benchmarks/ is the script's folder, first on sys.path

from jetcore import _core
from jetcore.models import registry
from jetcore.models.jet import JetInjector

STIFF = dict(preload_force_N=18.0, coulomb_pressure_coeff_m2=5.6e-6, viscous_friction_N_s_m=3.2, stribeck_coeff_s_m=2.0)
SETS = {"defaults": {}, "stiff friction": STIFF}
LAWS = ("regularized-full", "regularized")
TIGHT = dict(rtol=1e-11, atol=1e-11)


def timed(fns: dict, repeat: int) -> dict:
    """(fastest, median) seconds of each function, interleaved (stiff_jet.timings)."""
    return {k: (min(v), statistics.median(v)) for k, v in timings(fns, repeat).items()}


def shots(repeat: int) -> None:
    print("jet shot 304 V / 25 ms to 30 ms, rtol = atol = 1e-8")
    for name, params in SETS.items():
        model = JetInjector(**params)
        run = {law: (lambda law=law: model.simulate(304, 25, t_end_ms=30, rtol=1e-8, atol=1e-8, friction=law,
                                                    sample_times_ms=[1.0])) for law in LAWS}
        secs = timed(run, repeat)
        for law in LAWS:
            s = model.simulate(304, 25, t_end_ms=30, rtol=1e-8, atol=1e-8, friction=law).stats
            print(f"  {name:<15} {law:<17} steps {s['n_steps']:6d} rejected {s['n_rejected']:5d} "
                  f"f {s['n_rhs']:6d} events {s['n_events']:4d} | {secs[law][0] * 1e3:7.2f} ms fastest, "
                  f"{secs[law][1] * 1e3:7.2f} ms median")


def prediction(repeat: int) -> None:
    obs_t = np.round(np.arange(0.0, 30.0 + 1e-9, 0.1), 6)
    experiments = [{"step_voltage_V": v, "step_duration_ms": 25.0, "t_end_ms": 30.0,
                    "observations": [(q, float(t)) for q in ("coil_position", "piston_position") for t in obs_t]}
                   for v in (200.0, 304.0, 400.0)]
    print("\njet predict: 3 experiments, one parameter set, serial, DOPRI5 rtol 1e-8")
    for name, params in SETS.items():
        sets = [JetInjector(**params).all_params()]
        fns = {law: (lambda law=law: _core.jet_predict(sets, experiments, parallel=False, friction=law, rtol=1e-8))
               for law in LAWS}
        secs = timed(fns, repeat)
        diff = float(np.max(np.abs(np.asarray(fns[LAWS[0]]()[0]) - np.asarray(fns[LAWS[1]]()[0]))))
        print(f"  {name:<15} " + ", ".join(f"{law} {secs[law][0] * 1e3:6.2f} ms fastest / {secs[law][1] * 1e3:6.2f} "
                                           f"median" for law in LAWS) + f"; max |difference| {diff:.1e} mm")


def draw(rng: np.random.Generator) -> dict:
    out = {}
    for s in registry.kind("jet").parameters():
        lo, hi = s.lower, s.upper
        if lo > 0 and hi / lo > 20:
            out[s.name] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        else:
            out[s.name] = float(rng.uniform(lo, hi))
    return out


def band_time_constant_us(p: dict) -> float:
    """m_p / c at P = 0 (rust/core/src/models/jet/creep.rs), us."""
    ve = p["regularization_speed_m_s"]
    fs = p["preload_force_N"] * (1 + (p["breakaway_ratio"] - 1) * math.exp(-p["stribeck_coeff_s_m"] * ve))
    c = p["piston_damping_N_s_m"] + (fs + p["viscous_friction_N_s_m"] * ve) / ve
    return p["piston_mass_kg"] / c * 1e6 if c > 0 else math.inf


def accuracy(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    ts = np.linspace(0.0, 30.0, 3001)
    print(f"\naccuracy: {n} random plausible sets (seed {seed}), 304 V shot; differences in mm")
    print(f"  {'#':>3} {'tau_b us':>8} {'v_e':>6} | {'reduced-full':>12} {'full own':>9} | "
          f"{'steps full':>10} {'reduced':>7} | {'ms full':>7} {'reduced':>7}")
    rows = []
    for i in range(n):
        p = draw(rng)
        m = JetInjector(p)
        run = lambda law, **kw: m.simulate(304, 25, t_end_ms=30, friction=law, sample_times_ms=ts, **kw)  # noqa: E731
        full, red = run("regularized-full", **TIGHT), run("regularized", **TIGHT)
        own = run("regularized-full", rtol=1e-10, atol=1e-10)
        pos = lambda a, b: float(max(np.nanmax(np.abs(a.tip_position_mm - b.tip_position_mm)),  # noqa: E731
                                     np.nanmax(np.abs(a.coil_position_mm - b.coil_position_mm))))
        fns = {law: (lambda law=law: m.simulate(304, 25, t_end_ms=30, rtol=1e-8, atol=1e-8, friction=law,
                                                sample_times_ms=[1.0])) for law in LAWS}
        secs = timed(fns, 3)
        steps = {law: fns[law]().stats["n_steps"] for law in LAWS}
        row = (i, band_time_constant_us(p), p["regularization_speed_m_s"], pos(red, full), pos(own, full),
               steps[LAWS[0]], steps[LAWS[1]], secs[LAWS[0]][0] * 1e3, secs[LAWS[1]][0] * 1e3)
        rows.append(row)
        print(f"  {row[0]:3d} {row[1]:8.3f} {row[2]:6.4f} | {row[3]:12.1e} {row[4]:9.1e} | {row[5]:10d} {row[6]:7d} | "
              f"{row[7]:7.2f} {row[8]:7.2f}")
    d, own = np.array([r[3] for r in rows]), np.array([r[4] for r in rows])
    calm = own < 1e-4
    print(f"  largest difference {d.max():.1e} mm; where the full band's own change is < 1e-4 mm "
          f"({calm.sum()} of {len(rows)} sets): {d[calm].max():.1e} mm (median {np.median(d[calm]):.1e}); "
          f"elsewhere the difference / own change is at most {np.max(d[~calm] / own[~calm]) if (~calm).any() else 0:.2f}")
    print(f"  steps median full {np.median([r[5] for r in rows]):.0f}, reduced {np.median([r[6] for r in rows]):.0f}; "
          f"time sum full {sum(r[7] for r in rows):.1f} ms, reduced {sum(r[8] for r in rows):.1f} ms")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=21, help="timed runs per law")
    ap.add_argument("--sets", type=int, default=24, help="random parameter sets of the accuracy study")
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args(argv)
    shots(a.repeat)
    prediction(a.repeat)
    accuracy(a.sets, a.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

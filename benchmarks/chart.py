"""Benchmark: the 101-point injected-mass chart of the gas injector at 9 bar (1.00 ... 6.00 ms
every 0.05 ms, paper set) against the named baseline "scipy-reference", and its distance to the
chart's physical limit.

jetcore runs the chart with DOPRI5 (rtol = atol = 1e-8; closing phase in closed form, the
default) and with the paper's Euler at a fixed 1/3200 ms (closing phase integrated, the default
for Euler and the paper's procedure; and with the closed-form closing), each serial and parallel
(rayon over the closing phases). The baseline is the same chart from the plain scipy
``solve_ivp`` reference (``benchmarks/reference_gas.py``: DOP853, rtol 1e-8, atol 1e-10, one
hybrid run per pulse), measured in the same process. By default it runs all 101 points once
(about 4-10 s); ``--reference-every K`` times every K-th point and scales the time to 101
points (the printout says which).

    python benchmarks/chart.py                       # full comparison
    python benchmarks/chart.py --repeat 500          # more jetcore repetitions
    python benchmarks/chart.py --reference-every 10  # quicker baseline (11 points, scaled)

Prints the median wall time of each variant, its ratio to the baseline, the agreement of the
charts (closed form vs numerical closing included), the physical limit and the goals (DOPRI5
<= 1.0 ms and >= 4000x the baseline; Euler <= 10 ms, judged on the paper's procedure and
printed for the closed-form closing too).

Physical limit. The opening phase is nonlinear (the coil current) and is integrated once per
chart; it is timed alone as a one-pulse 6 ms chart (whose single closing phase costs ~1% of
it). After the pulse the chart can do no better than resolve every event of every closing
phase (each impact, reversal and rest changes the trajectory), and one event costs at least one
evaluation of the closed form, exp and sin / cos: timed here with numpy over 10^6 points. The
limit is the opening plus events x that cost (divided by the cores for the parallel chart); the
printout gives the chart's distance to it. Timings depend on the machine and its load; run it on
an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_gas as ref  # noqa: E402  (puts tests/ on sys.path, imports no jetcore)

from jetcore import _core  # noqa: E402
from jetcore.models.gas import PAPER_EULER_DT_MS, GasInjector  # noqa: E402

PRESSURE_BAR = 9.0
TIMES_MS = np.round(1.0 + 0.05 * np.arange(101), 9)
GOAL_DOPRI5_MS = 1.0
GOAL_DOPRI5_RATIO = 4000.0
GOAL_EULER_MS = 10.0
DOPRI5 = "dopri5 rtol 1e-8"
EULER = "euler 1/3200 ms"
EULER_CF = "euler 1/3200 ms + closed form"


def median_seconds(fn, repeat: int, warmup: int = 3) -> float:
    for _ in range(warmup):
        fn()
    secs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        secs.append(time.perf_counter() - t0)
    return statistics.median(secs)


def reference_chart(every: int):
    """(seconds for 101 points, masses at the timed points, timed points, how)."""
    pts = TIMES_MS[::every]
    masses = []
    t0 = time.perf_counter()
    for tm in pts:
        masses.append(ref.injected_mass_mg(float(tm), PRESSURE_BAR))
    sec = time.perf_counter() - t0
    if every == 1:
        return sec, np.array(masses), pts, "all 101 points, run once"
    return sec * len(TIMES_MS) / len(pts), np.array(masses), pts, \
        f"{len(pts)} of 101 points (every {every}th), time scaled to 101"


def closed_form_eval_seconds(n: int = 1_000_000, repeat: int = 7) -> float:
    """Seconds per evaluation of exp(-zeta t) (cos wt, sin wt), vectorised (numpy)."""
    t = np.linspace(0.0, 3.0, n)

    def once():
        e = np.exp(-0.05 * t)
        return e * np.cos(0.9987 * t), e * np.sin(0.9987 * t)

    return median_seconds(once, repeat, warmup=1) / n


def chart_events(inj: GasInjector):
    """(events of the opening phase to the longest pulse, events of all closing phases)."""
    closing = 0
    for tm in TIMES_MS:
        r = inj.simulate(float(tm), PRESSURE_BAR)
        closing += int(np.sum(np.asarray(r.events["t_ms"]) > tm))
    r = inj.simulate(float(TIMES_MS[-1]), PRESSURE_BAR)
    opening = int(np.sum(np.asarray(r.events["t_ms"]) <= TIMES_MS[-1]))
    return opening, closing


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200, help="timed repetitions of each DOPRI5 variant (median)")
    ap.add_argument("--euler-repeat", type=int, default=30, help="repetitions of the Euler variants")
    ap.add_argument("--reference-every", type=int, default=1, help="time every K-th point of the baseline")
    a = ap.parse_args(argv)

    inj = GasInjector.paper()
    cpus = os.cpu_count() or 1
    print(f"chart: gas injector, paper set, {PRESSURE_BAR:g} bar, {len(TIMES_MS)} pulses "
          f"{TIMES_MS[0]:g} ... {TIMES_MS[-1]:g} ms; {cpus} CPUs")

    print(f"baseline {ref.NAME}: solve_ivp DOP853 rtol 1e-8 atol 1e-10 ...", flush=True)
    ref_sec, ref_masses, ref_pts, how = reference_chart(max(1, a.reference_every))
    print(f"  {ref_sec * 1e3:10.1f} ms per chart ({how})")

    dop = dict(integrator="dopri5", rtol=1e-8)
    eul = dict(integrator="euler", dt_ms=PAPER_EULER_DT_MS)
    variants = [
        (f"{DOPRI5}, serial", dict(dop, parallel=False), a.repeat),
        (f"{DOPRI5}, parallel", dict(dop, parallel=True), a.repeat),
        (f"{DOPRI5}, numerical closing, par.", dict(dop, parallel=True, closing="numerical"), max(10, a.repeat // 10)),
        (f"{EULER}, serial", dict(eul, parallel=False), a.euler_repeat),
        (f"{EULER}, parallel", dict(eul, parallel=True), a.euler_repeat),
        (f"{EULER_CF}, serial", dict(eul, parallel=False, closing="analytic"), a.repeat),
        (f"{EULER_CF}, parallel", dict(eul, parallel=True, closing="analytic"), a.repeat),
    ]
    results = {}
    print(f"{'variant':42s} {'median':>10s} {'vs ' + ref.NAME:>22s}")
    for name, kw, rep in variants:
        sec = median_seconds(lambda kw=kw: inj.chart(TIMES_MS, PRESSURE_BAR, **kw), rep)
        results[name] = (sec, inj.chart(TIMES_MS, PRESSURE_BAR, **kw))
        print(f"{name:42s} {sec * 1e3:8.3f} ms {ref_sec / sec:18.0f}x faster")

    dop_sec, dop_c = results[f"{DOPRI5}, parallel"]
    _, num_c = results[f"{DOPRI5}, numerical closing, par."]
    _, eul_c = results[f"{EULER}, parallel"]
    _, eulcf_c = results[f"{EULER_CF}, parallel"]
    sel = np.isin(TIMES_MS, ref_pts)
    lin = TIMES_MS >= 4.0
    tight = dict(integrator="dopri5", rtol=1e-12, event_tol=1e-15, parallel=True)
    p = inj.dimensionless()
    cf_tight = _core.gas_chart(TIMES_MS, PRESSURE_BAR, params=p, closing="analytic", **tight)
    num_tight = _core.gas_chart(TIMES_MS, PRESSURE_BAR, params=p, closing="numerical", **tight)
    print("agreement:")
    print(f"  dopri5 vs {ref.NAME}: max |diff| {np.max(np.abs(dop_c[sel] - ref_masses)):.2e} mg "
          f"over {sel.sum()} points")
    print(f"  closed-form vs numerical closing: {np.max(np.abs(cf_tight - num_tight)):.2e} mg at "
          f"rtol 1e-12 / event_tol 1e-15, {np.max(np.abs(dop_c - num_c)):.2e} mg at rtol 1e-8")
    for name, c in ((EULER, eul_c), (EULER_CF, eulcf_c)):
        print(f"  {name} vs dopri5: max |diff| {np.max(np.abs(c - dop_c)[~lin]):.2e} mg "
              f"(bounce zone t < 4 ms), {np.max(np.abs(c - dop_c)[lin]):.2e} mg (t >= 4 ms)")
    same = all(np.array_equal(results[f"{n}, serial"][1], results[f"{n}, parallel"][1])
               for n in (DOPRI5, EULER, EULER_CF))
    print(f"  serial == parallel (bit for bit): {same}")

    t_open = median_seconds(lambda: inj.chart(np.array([TIMES_MS[-1]]), PRESSURE_BAR, **dop), a.repeat)
    t_eval = closed_form_eval_seconds()
    n_open, n_close = chart_events(inj)
    floor_serial = t_open + n_close * t_eval
    floor_parallel = t_open + n_close * t_eval / cpus
    best_dop = min(results[f"{DOPRI5}, serial"][0], dop_sec)
    print("physical limit:")
    print(f"  opening phase, integrated once ({n_open} events): {t_open * 1e3:.3f} ms; closing phases: "
          f"{n_close} events x {t_eval * 1e9:.1f} ns (one closed-form evaluation) = {n_close * t_eval * 1e3:.3f} ms")
    print(f"  limit {floor_serial * 1e3:.3f} ms serial, {floor_parallel * 1e3:.3f} ms on {cpus} cores; "
          f"the dopri5 chart is {results[f'{DOPRI5}, serial'][0] / floor_serial:.1f}x (serial) and "
          f"{dop_sec / floor_parallel:.1f}x (parallel) above it")

    print("goals:")
    print(f"  dopri5 chart <= {GOAL_DOPRI5_MS:g} ms: {best_dop * 1e3:.3f} ms -> "
          f"{'met' if best_dop * 1e3 <= GOAL_DOPRI5_MS else 'NOT met'}")
    print(f"  dopri5 >= {GOAL_DOPRI5_RATIO:g}x {ref.NAME}: {ref_sec / best_dop:.0f}x -> "
          f"{'met' if ref_sec / best_dop >= GOAL_DOPRI5_RATIO else 'NOT met'}")
    for name in (EULER, EULER_CF):
        best = min(results[f"{name}, serial"][0], results[f"{name}, parallel"][0])
        print(f"  {name} chart <= {GOAL_EULER_MS:g} ms: {best * 1e3:.3f} ms -> "
              f"{'met' if best * 1e3 <= GOAL_EULER_MS else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: the 101-point injected-mass chart of the gas injector at 9 bar (1.00 ... 6.00 ms
every 0.05 ms, paper set) against the named baseline "scipy-reference".

jetcore runs the chart with DOPRI5 (rtol = atol = 1e-8) and with the paper's Euler at a fixed
1/3200 ms, each serial and parallel (rayon over the closing phases). The baseline is the same
chart from the plain scipy ``solve_ivp`` reference (``benchmarks/reference_gas.py``: DOP853,
rtol 1e-8, atol 1e-10, one hybrid run per pulse), measured in the same process. By default it
runs all 101 points once (about 4-10 s); ``--reference-every K`` times every K-th point and
scales the time to 101 points (the printout says which).

    python benchmarks/chart.py                       # full comparison
    python benchmarks/chart.py --repeat 500          # more jetcore repetitions
    python benchmarks/chart.py --reference-every 10  # quicker baseline (11 points, scaled)

Prints the median wall time of each variant, its ratio to the baseline, the goals (DOPRI5
<= 2 ms and >= 1000x the baseline; Euler <= 20 ms) and the agreement of the charts. Timings
depend on the machine and its load; run it on an otherwise idle machine.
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

from jetcore.models.gas import PAPER_EULER_DT_MS, GasInjector  # noqa: E402

PRESSURE_BAR = 9.0
TIMES_MS = np.round(1.0 + 0.05 * np.arange(101), 9)
GOAL_DOPRI5_MS = 2.0
GOAL_DOPRI5_RATIO = 1000.0
GOAL_EULER_MS = 20.0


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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200, help="timed repetitions of each jetcore variant (median)")
    ap.add_argument("--euler-repeat", type=int, default=30, help="repetitions of the Euler variants")
    ap.add_argument("--reference-every", type=int, default=1, help="time every K-th point of the baseline")
    a = ap.parse_args(argv)

    inj = GasInjector.paper()
    print(f"chart: gas injector, paper set, {PRESSURE_BAR:g} bar, {len(TIMES_MS)} pulses "
          f"{TIMES_MS[0]:g} ... {TIMES_MS[-1]:g} ms; {os.cpu_count()} CPUs")

    print(f"baseline {ref.NAME}: solve_ivp DOP853 rtol 1e-8 atol 1e-10 ...", flush=True)
    ref_sec, ref_masses, ref_pts, how = reference_chart(max(1, a.reference_every))
    print(f"  {ref_sec * 1e3:10.1f} ms per chart ({how})")

    variants = [
        ("dopri5 rtol 1e-8, serial", dict(integrator="dopri5", rtol=1e-8, parallel=False), a.repeat),
        ("dopri5 rtol 1e-8, parallel", dict(integrator="dopri5", rtol=1e-8, parallel=True), a.repeat),
        ("euler 1/3200 ms, serial", dict(integrator="euler", dt_ms=PAPER_EULER_DT_MS, parallel=False), a.euler_repeat),
        ("euler 1/3200 ms, parallel", dict(integrator="euler", dt_ms=PAPER_EULER_DT_MS, parallel=True), a.euler_repeat),
    ]
    results = {}
    print(f"{'variant':30s} {'median':>10s} {'vs ' + ref.NAME:>22s}")
    for name, kw, rep in variants:
        sec = median_seconds(lambda kw=kw: inj.chart(TIMES_MS, PRESSURE_BAR, **kw), rep)
        results[name] = (sec, inj.chart(TIMES_MS, PRESSURE_BAR, **kw))
        print(f"{name:30s} {sec * 1e3:8.3f} ms {ref_sec / sec:18.0f}x faster")

    dop_sec, dop = results["dopri5 rtol 1e-8, parallel"]
    eul_sec, eul = results["euler 1/3200 ms, parallel"]
    sel = np.isin(TIMES_MS, ref_pts)
    print("agreement:")
    print(f"  dopri5 vs {ref.NAME}: max |diff| {np.max(np.abs(dop[sel] - ref_masses)):.2e} mg "
          f"over {sel.sum()} points")
    print(f"  euler 1/3200 ms vs dopri5: max |diff| {np.max(np.abs(eul - dop)):.2e} mg "
          f"(bounce zone t < 4 ms), {np.max(np.abs(eul - dop)[TIMES_MS >= 4.0]):.2e} mg (t >= 4 ms)")
    print(f"  serial == parallel (bit for bit): "
          f"{np.array_equal(results['dopri5 rtol 1e-8, serial'][1], dop) and np.array_equal(results['euler 1/3200 ms, serial'][1], eul)}")
    print("goals:")
    best_dop = min(results["dopri5 rtol 1e-8, serial"][0], dop_sec)
    best_eul = min(results["euler 1/3200 ms, serial"][0], eul_sec)
    print(f"  dopri5 chart <= {GOAL_DOPRI5_MS:g} ms: {best_dop * 1e3:.3f} ms -> "
          f"{'met' if best_dop * 1e3 <= GOAL_DOPRI5_MS else 'NOT met'}")
    print(f"  dopri5 >= {GOAL_DOPRI5_RATIO:g}x {ref.NAME}: {ref_sec / best_dop:.0f}x -> "
          f"{'met' if ref_sec / best_dop >= GOAL_DOPRI5_RATIO else 'NOT met'}")
    print(f"  euler chart <= {GOAL_EULER_MS:g} ms: {best_eul * 1e3:.3f} ms -> "
          f"{'met' if best_eul * 1e3 <= GOAL_EULER_MS else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

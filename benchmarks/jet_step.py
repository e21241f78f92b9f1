"""Benchmark: the jet injector's 18 ms step response (304 V step, spec defaults, regularized
friction; paper 000 says its LabVIEW model took 10-20 s for this) with DOPRI5 rtol 1e-8,
against the named baseline "scipy-reference" (``benchmarks/reference_jet.py``: solve_ivp DOP853,
rtol 1e-8) measured in the same process.

    python benchmarks/jet_step.py                 # 304 V, 18 ms
    python benchmarks/jet_step.py --repeat 1000 --reference-repeat 10

jetcore records the whole trajectory (every accepted step), as the baseline does. Prints the
median wall time of each, the ratio, the goal (< 1 ms) and how closely the two runs agree
(jet speed at its peak, positions at 18 ms). Timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_jet as ref  # noqa: E402  (puts tests/ on sys.path, imports no jetcore)

from jetcore.models.jet import JetInjector  # noqa: E402

VOLTAGE_V = 304.0
DURATION_MS = 25.0
T_END_MS = 18.0
GOAL_MS = 1.0
PAPER_SECONDS = (10.0, 20.0)


def median_seconds(fn, repeat: int, warmup: int = 3) -> float:
    for _ in range(warmup):
        fn()
    secs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        secs.append(time.perf_counter() - t0)
    return statistics.median(secs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--voltage", type=float, default=VOLTAGE_V)
    ap.add_argument("--repeat", type=int, default=300, help="timed jetcore runs (median)")
    ap.add_argument("--reference-repeat", type=int, default=5, help="timed baseline runs (median)")
    a = ap.parse_args(argv)

    model = JetInjector()

    def run():
        return model.simulate(voltage=a.voltage, duration_ms=DURATION_MS, t_end_ms=T_END_MS, rtol=1e-8)

    print(f"jet step: {a.voltage:g} V step (of {DURATION_MS:g} ms), run to {T_END_MS:g} ms, spec defaults, "
          "regularized friction")
    ref_sec, ref_res = ref.time_step_response(a.voltage, DURATION_MS, T_END_MS, repeat=a.reference_repeat, rtol=1e-8)
    sec = median_seconds(run, a.repeat)
    shot = run()
    print(f"{'variant':34s} {'median':>10s} {'vs ' + ref.NAME:>22s}")
    print(f"{ref.NAME + ' (DOP853 rtol 1e-8)':34s} {ref_sec * 1e3:8.3f} ms {'1x':>22s}")
    print(f"{'jetcore dopri5 rtol 1e-8':34s} {sec * 1e3:8.3f} ms {ref_sec / sec:20.0f}x faster "
          f"({len(shot.t_ms)} steps recorded, {shot.stats['n_rhs']} rhs)")
    print(f"paper 000's model: {PAPER_SECONDS[0]:g}-{PAPER_SECONDS[1]:g} s -> "
          f"{PAPER_SECONDS[0] / sec:.0e}-{PAPER_SECONDS[1] / sec:.0e}x")
    s = shot.summary()
    print("agreement:")
    print(f"  peak jet speed  jetcore {s['peak_jet_speed_m_s']:.6f} m/s, {ref.NAME} "
          f"{ref_res.summary['peak_jet_speed_m_s']:.6f} m/s")
    coil = np.interp(T_END_MS, shot.t_ms, shot.coil_position_mm)
    tip = np.interp(T_END_MS, shot.t_ms, shot.tip_position_mm)
    print(f"  at {T_END_MS:g} ms      coil {coil:.6f} mm (ref {ref_res.coil_position_mm[-1]:.6f}), "
          f"piston tip {tip:.6f} mm (ref {ref_res.piston_position_mm[-1]:.6f})")
    print(f"goal: {T_END_MS:g} ms step response < {GOAL_MS:g} ms: {sec * 1e3:.3f} ms -> "
          f"{'met' if sec * 1e3 < GOAL_MS else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

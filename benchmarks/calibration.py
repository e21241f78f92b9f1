"""Benchmark: a full calibration of the gas injector's default free set (paper 001's seven groups
plus A_FO) on a 101-point 9 bar chart with std, goal under 1 s on this machine.

Data: the paper set's chart at 9 bar, 1.00-6.00 ms every 0.05 ms (the paper's calibration chart),
plus Gaussian noise of 0.05 mg (seeded). Start: every free parameter 2 % off the truth (signs
seeded), as a fit starting from a nearby published set is. Each run is a different seed (noise
and start), so the median covers the fit's own variation as well as the machine's. Reported per
run: wall time of ``calibrate_model`` (fit, uncertainty, metrics before and after) and its CPU
time over all threads (a load-independent measure of the work), model calls
(one call = one parallel Rust evaluation of one or more parameter sets), chi^2/dof after the fit.

Run: ``python benchmarks/calibration.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from jetcore.fit.calibrate import calibrate_model
from jetcore.models import registry
from jetcore.models.gas import GasInjector
from jetcore.models.gas.problem import GasProblem
from jetcore.data.synthetic import table

DEFAULT_FREE_GAS = registry.kind("gas_injector").default_free()

GOAL_S = 1.0
CHART_MS = np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10)
STD_MG = 0.05
START_OFFSET = 0.02


def one_run(seed: int) -> dict:
    truth = GasInjector.paper()
    data = table(truth, pressures_bar=9.0, injection_times_ms=CHART_MS, std=STD_MG, seed=seed)
    names = [p.name for p in DEFAULT_FREE_GAS]
    signs = np.random.default_rng(1000 + seed).choice([-1.0, 1.0], len(names))
    values = truth.dimensionless()
    start = truth.with_params(**{n: values[n] * (1 + START_OFFSET * s) for n, s in zip(names, signs)})
    t0, c0 = time.perf_counter(), time.process_time()
    report = calibrate_model(start, data)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"seconds": seconds, "cpu": cpu, "calls": report.result.n_model_calls,
            "chi2_before": report.metrics_before["chi2_per_dof"], "chi2_after": report.metrics_after["chi2_per_dof"],
            "rms_after": report.metrics_after["rms"]}


def model_call_ms(rows: int, repeats: int = 7) -> float:
    truth = GasInjector.paper()
    data = table(truth, pressures_bar=9.0, injection_times_ms=CHART_MS, std=STD_MG, seed=0)
    problem = GasProblem(truth, data)
    names = [p.name for p in DEFAULT_FREE_GAS]
    x = problem.initial(names)
    thetas = np.repeat(x[None, :], rows, axis=0) * (1 + 1e-3 * np.arange(rows))[:, None]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        problem.predict(names, thetas)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="number of calibrations (seeds 0..N-1), default 5")
    args = parser.parse_args()
    one_run(99)  # warm-up: imports, first call
    print(f"gas injector, default free set ({len(DEFAULT_FREE_GAS)} parameters), 101-point 9 bar chart, "
          f"std {STD_MG} mg, start {START_OFFSET:.0%} off; {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"one model call: 1 parameter set {model_call_ms(1):.1f} ms, "
          f"{len(DEFAULT_FREE_GAS)} sets (a Jacobian) {model_call_ms(len(DEFAULT_FREE_GAS)):.1f} ms")
    runs = []
    for seed in range(args.runs):
        r = one_run(seed)
        runs.append(r)
        print(f"  seed {seed}: {r['seconds']:.3f} s (CPU {r['cpu']:.3f} s), {r['calls']} model calls, chi2/dof "
              f"{r['chi2_before']:.1f} -> {r['chi2_after']:.3f}, RMS {r['rms_after']:.4f} mg")
    median = statistics.median(r["seconds"] for r in runs)
    calls = statistics.median(r["calls"] for r in runs)
    cpu = statistics.median(r["cpu"] for r in runs)
    verdict = "meets" if median < GOAL_S else "misses"
    print(f"median {median:.3f} s wall, {cpu:.3f} s CPU (all threads) over {len(runs)} calibrations "
          f"({calls:g} model calls); goal {GOAL_S:g} s wall: {verdict} it")
    if os.getloadavg()[0] > 1.5:
        print("note: the machine is busy (load average above 1.5 on 2 cores): wall times are inflated")


if __name__ == "__main__":
    main()

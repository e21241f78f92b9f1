"""Benchmark: tolerance studies on Dask (issue 15). A gas study (g4, xi, a_fo_m2 at +-5/5/3 %, the
101-point 9 bar chart, DOPRI5 rtol 1e-8) measured as

- charts per second on a LocalCluster of 1 and of 2 worker processes, each worker sweeping on
  one core (RAYON_NUM_THREADS=1), reached through its tcp:// address as a remote cluster would
  be; the scaling is 2 workers / 1 worker (the named baseline "one-worker");
- charts per second on ``--scheduler threads`` (one in-process worker, each sweep on every core)
  and ``processes`` (the default local cluster: a worker per core);
- the wall time of a ``--study-samples`` (default 10^5) Monte Carlo study on ``processes``,
  against the named baseline "plain-sweep": the same charts as one ``GasInjector.sweep`` per
  chunk in this process, without Dask (the engine's overhead is the difference).

    python benchmarks/tolerance_scaling.py [--samples 2000] [--study-samples 100000] [--chunk 256]

Every configuration gives the same numbers (checked: the mean chart is compared bit for bit).
Timings depend on the machine and its load; the number of cores is printed.
"""

from __future__ import annotations

import argparse
import logging
import os
import time

import numpy as np

from jetcore.models import registry
from jetcore.tolerance import run_study, spread_space
from jetcore.tolerance.sampling import MonteCarloSampler, chunk_bounds

SPREADS = {"g4": 0.05, "xi": 0.05, "a_fo_m2": 0.03}


def study_setup():
    kind = registry.kind("gas")
    model = kind.default_model()
    space = spread_space(kind, model, SPREADS)
    return space, kind.tolerance_outputs(model, space.names, pressure_bar=9.0)


def timed(outputs, space, n, scheduler, chunk, **kw):
    t0 = time.perf_counter()
    r = run_study(outputs, space, n, seed=1, scheduler=scheduler, chunk=chunk, **kw)
    return time.perf_counter() - t0, r


def on_local_cluster(n_workers, outputs, space, n, chunk):
    """(seconds, report) on a LocalCluster of ``n_workers`` one-core workers (start-up not timed)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR, env={"RAYON_NUM_THREADS": "1"}) as cluster:
        run_study(outputs, space, 2 * chunk * n_workers, seed=2, scheduler=cluster.scheduler_address, chunk=chunk)  # warm
        return timed(outputs, space, n, cluster.scheduler_address, chunk)


def plain_sweep_seconds(outputs, space, n, chunk):
    sampler = MonteCarloSampler(space, n, 1)
    t0 = time.perf_counter()
    for a, b in chunk_bounds(n, chunk):
        outputs.evaluate(sampler.rows(a, b))
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000, help="charts per scaling measurement (default 2000)")
    ap.add_argument("--study-samples", type=int, default=100_000, help="samples of the timed study (default 10^5)")
    ap.add_argument("--chunk", type=int, default=256, help="charts per chunk (default 256)")
    a = ap.parse_args(argv)
    space, outputs = study_setup()
    n, chunk = a.samples, a.chunk
    print(f"gas study: {', '.join(f'{k} +-{v:g}' for k, v in SPREADS.items())}; {len(outputs.injection_time_ms)}-point "
          f"chart at 9 bar; {os.cpu_count()} cores; chunks of {chunk}")
    results = {}
    for workers in (1, 2):
        secs, r = on_local_cluster(workers, outputs, space, n, chunk)
        results[f"local cluster, {workers} one-core worker{'s' if workers > 1 else ''}"] = (secs, r)
    for scheduler in ("threads", "processes"):
        timed(outputs, space, chunk, scheduler, chunk)  # warm
        results[f"scheduler {scheduler} (start-up included)"] = timed(outputs, space, n, scheduler, chunk)
    print(f"  {'configuration':<48} {'seconds':>8} {'charts/s':>9}")
    for name, (secs, _) in results.items():
        print(f"  {name:<48} {secs:8.2f} {n / secs:9.0f}")
    one = results["local cluster, 1 one-core worker"][0]
    two = results["local cluster, 2 one-core workers"][0]
    print(f"scaling 2 workers / baseline one-worker: {one / two:.2f}x (ideal 2 on 2 idle cores)")
    means = {name: r["mean"] for name, (_, r) in results.items()}
    print("every configuration gives the same mean chart, bit for bit:", len({str(m) for m in means.values()}) == 1)

    m = a.study_samples
    base = plain_sweep_seconds(outputs, space, min(m, 4 * chunk), chunk) * m / min(m, 4 * chunk)
    secs, r = timed(outputs, space, m, "processes", chunk)
    print(f"{m}-sample Monte Carlo study on processes: {secs:.1f} s ({m / secs:.0f} charts/s); baseline "
          f"plain-sweep (one process, no Dask, timed on {min(m, 4 * chunk)} charts and scaled): {base:.1f} s; "
          f"ratio {base / secs:.2f}")
    k = r["injection_time_ms"].index(6.0)
    print(f"  6 ms pulse: mean {r['mean'][k]:.4f} mg, std {r['std'][k]:.4f} mg, 1-99 % "
          f"{r['quantiles']['0.01'][k]:.4f}..{r['quantiles']['0.99'][k]:.4f} mg; failed samples {r['failed_samples']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: the peak memory of a tolerance study does not grow with its sample count (issue 13,
item 4; issue 15: streaming aggregation).

Each study runs as a fresh ``python -m jetcore tolerance`` process (gas, 9 bar, an 11-point chart
1-6 ms every 0.5 ms, g4 and xi +-5 %, Monte Carlo on the ``threads`` scheduler); its peak resident
set size comes from ``os.wait4``. The baseline is the smallest study of the same run.

    python benchmarks/tolerance_memory.py [--samples 10000 100000]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time


def peak_rss_mb(samples: int) -> tuple:
    cmd = [sys.executable, "-m", "jetcore", "tolerance", "--model", "gas", "--step-ms", "0.5", "--spread", "g4=0.05",
           "--spread", "xi=0.05", "--samples", str(samples), "--scheduler", "threads", "--quiet", "--json"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"the study of {samples} samples failed: {' '.join(cmd)}")
    return usage.ru_maxrss / 1024.0, time.perf_counter() - t0  # ru_maxrss is in kB on Linux


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, nargs="+", default=[10_000, 100_000], help="sample counts, smallest first")
    a = ap.parse_args()
    rows = [(n, *peak_rss_mb(n)) for n in sorted(a.samples)]
    base = rows[0][1]
    print(f"peak RSS of 'jetcore tolerance' (gas, 11-point chart, threads), baseline: {rows[0][0]} samples")
    for n, mb, secs in rows:
        print(f"  {n:>9} samples: {mb:7.1f} MB ({mb / base:4.2f}x the baseline), {secs:6.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

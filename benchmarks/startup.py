"""Benchmark: start-up as whole processes (issue 13, item 3).

Each command runs ``--repeat`` times as a fresh process (after one warm-up run, so that the
file cache is warm for every command alike); the median wall time is printed with its ratio to
the baseline ``python -c "import numpy"`` measured in the same run, interleaved with the others
so that a change of load hits all alike.

    python benchmarks/startup.py [--repeat 15]

Goals: ``import jetcore`` <= 0.12 s; ``jetcore chart --pressure-bar 9 --json`` <= 4x the baseline.
The chart runs as ``python -m jetcore`` (the ``jetcore`` script is the same entry point behind a
console-script shim).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "baseline: python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
    "python -c 'import jetcore'": [sys.executable, "-c", "import jetcore"],
    "jetcore --help": [sys.executable, "-m", "jetcore", "--help"],
    "jetcore chart --pressure-bar 9 --json": [sys.executable, "-m", "jetcore", "chart", "--pressure-bar", "9", "--json"],
}
BASELINE = "baseline: python -c 'import numpy'"


def wall_time(cmd: list) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=15, help="runs per command (default 15)")
    a = ap.parse_args()
    times = {name: [] for name in COMMANDS}
    for cmd in COMMANDS.values():
        wall_time(cmd)
    for _ in range(a.repeat):
        for name, cmd in COMMANDS.items():
            times[name].append(wall_time(cmd))
    base = statistics.median(times[BASELINE])
    print(f"median of {a.repeat} fresh processes each (interleaved), {sys.executable}")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"  {name:<40} {med:7.3f} s  (min {min(ts):.3f} s)  {med / base:5.2f}x the baseline")
    jet_import = statistics.median(times["python -c 'import jetcore'"])
    chart = statistics.median(times["jetcore chart --pressure-bar 9 --json"])
    print(f"goals: import jetcore {jet_import:.3f} s <= 0.12 s: {'met' if jet_import <= 0.12 else 'not met'}; "
          f"chart {chart / base:.2f}x <= 4x the baseline: {'met' if chart <= 4 * base else 'not met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

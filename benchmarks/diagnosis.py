"""Time of a full diagnosis (base fit + score-test ranking of the whole catalogue + refit of the
top three) on a 3-pressure chart dataset (303 points, the bundled ``gas_eddy_lag``).
Goal (issue 6): under 10 s on this machine.

    python benchmarks/diagnosis.py [--repeat N]
"""

import argparse
import statistics
import time

from jetcore.datasets import bundled
from jetcore.diagnose import diagnose
from jetcore.gas import GasInjector


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    data = bundled("gas_eddy_lag")
    times, calls = [], 0
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        d = diagnose(GasInjector.paper(), data, top=3)
        times.append(time.perf_counter() - t0)
    print(f"full diagnosis of {len(data)} observations (3 pressures), {len(d.ranking)} candidates, top 3 refit:")
    print(f"  median {statistics.median(times):.2f} s over {a.repeat} runs (min {min(times):.2f} s); goal 10 s")
    print(f"  verdict: {d.verdict['message']}")


if __name__ == "__main__":
    main()

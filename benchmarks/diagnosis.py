"""Time of a full diagnosis (base fit + score test and screen of the whole catalogue + refit of the
top three) on a 3-pressure chart dataset (303 points, the bundled ``gas_eddy_lag``).
Goal (issue 6): under 10 s on this machine. Baseline measured in the same run: one fit of the
base model alone with the diagnosis's fit settings (what a plain calibration costs), so the ratio
says what the diagnosis adds.

    python benchmarks/diagnosis.py [--repeat N]
"""

import argparse
import statistics
import time

from jetcore.fit.engine import fit
from jetcore.data.bundled import bundled
from jetcore.diagnose import diagnose
from jetcore.diagnose.selection import FIT_BUDGET, FIT_TOL
from jetcore.models import registry
from jetcore.models.gas import GasInjector


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    data = bundled("gas_eddy_lag")
    times, base_times = [], []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        kind = registry.kind("gas_injector")
        fit(kind.problem(GasInjector.paper(), data), kind.default_free(),
            fd_step=kind.fit_settings["fd_step"], max_calls=FIT_BUDGET, tol=FIT_TOL)
        base_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        d = diagnose(GasInjector.paper(), data, top=3)
        times.append(time.perf_counter() - t0)
    t, tb = statistics.median(times), statistics.median(base_times)
    print(f"full diagnosis of {len(data)} observations (3 pressures), {len(d.ranking)} candidates, top 3 refit:")
    print(f"  median {t:.2f} s over {a.repeat} runs (min {min(times):.2f} s); goal 10 s")
    print(f"  baseline, one base-model fit: median {tb:.2f} s; diagnosis = {t / tb:.1f}x a plain calibration")
    print(f"  verdict: {d.verdict['message']}")


if __name__ == "__main__":
    main()

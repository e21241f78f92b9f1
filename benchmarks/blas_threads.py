"""Benchmark: a diagnosis with one BLAS thread (jetcore's setting, jetcore.fit.blas) against the
same diagnosis with the BLAS library's own thread count (the baseline: threadpoolctl's limit
replaced by a no-op in that process).

Data: one case of the robustness benchmark (benchmarks/diagnosis_robustness.py: the independent
reference model, base parameters 5 % off, the bench layout), made once. Each run is a fresh
process (so that a BLAS thread pool never started by one variant cannot help the other),
interleaved, ``--repeat`` of each. Printed: wall seconds per variant (median), their ratio, the
model runs and whether both gave the same verdict.

Run: ``python benchmarks/blas_threads.py [--model jet|gas] [--truth EFFECT|none] [--seed N] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: One diagnosis in a fresh process; with "threaded" the BLAS limit is disabled before jetcore runs.
RUN = """
import contextlib, json, sys, time
import pandas as pd
if sys.argv[2] == "threaded":
    import threadpoolctl
    threadpoolctl.threadpool_limits = lambda *a, **k: contextlib.nullcontext()
from jetcore.data import Measurements
from jetcore.diagnose import diagnose
from jetcore.models import registry
from jetcore.fit import problem as P
runs = [0]
predict = P.ModelProblem.predict
def counted(self, names, thetas):
    import numpy as np
    runs[0] += np.atleast_2d(thetas).shape[0]
    return predict(self, names, thetas)
P.ModelProblem.predict = counted
data = Measurements.from_frame(pd.read_csv(sys.argv[1]), source=sys.argv[1])
kind = registry.kind(sys.argv[3])
t0 = time.perf_counter()
d = diagnose(kind.default_model(), data)
print(json.dumps({"seconds": time.perf_counter() - t0, "runs": runs[0], "verdict": d.verdict["message"]}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", choices=["jet", "gas"], default="jet")
    ap.add_argument("--truth", default="none", help="the hidden effect (default: none)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from diagnosis_robustness import table_for, truth_case  # noqa: E402  (the same cases)

    model = {"jet": "jet_injector", "gas": "gas_injector"}[a.model]
    effect = None if a.truth.lower() == "none" else a.truth
    case = truth_case(model, effect, a.seed, 0.05, (0.25, 2.0))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.csv"
        table_for(case, None, 2).frame.to_csv(path, index=False)
        out = {"one thread": [], "threaded": []}
        for _ in range(a.repeat):
            for variant in out:
                mode = "threaded" if variant == "threaded" else "limited"
                res = subprocess.run([sys.executable, "-c", RUN, str(path), mode, model], check=True,
                                     capture_output=True, text=True)
                out[variant].append(json.loads(res.stdout.strip().splitlines()[-1]))
    for variant, rs in out.items():
        each = ", ".join(f"{r['seconds']:.2f}" for r in rs)
        print(f"{variant:10s}: median {statistics.median(r['seconds'] for r in rs):6.2f} s ({each}), "
              f"{rs[0]['runs']} model runs")
    ratio = statistics.median(r["seconds"] for r in out["threaded"]) / statistics.median(
        r["seconds"] for r in out["one thread"])
    same = len({r["verdict"] for rs in out.values() for r in rs}) == 1
    print(f"baseline (threaded BLAS) / one BLAS thread: {ratio:.2f}x; same verdict in every run: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

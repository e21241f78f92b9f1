"""Named baseline "scipy reference" for the jet injector (paper 000): pure Python + solve_ivp.

The implementation lives in ``tests/reference/jet.py`` (so that the tests can use it as an
independent cross-check); this file puts ``tests/`` on ``sys.path``, re-exports its public API
and times it. It imports nothing from ``jetcore``.

    python benchmarks/reference_jet.py                  # 304 V / 25 ms step, summary + timing
    python benchmarks/reference_jet.py --t-end 18       # the paper's 18 ms step response
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

_TESTS = Path(__file__).resolve().parents[1] / "tests"
if str(_TESTS) not in sys.path:
    sys.path.insert(0, str(_TESTS))

from reference import jet as model  # noqa: E402
from reference.jet import (  # noqa: E402,F401  (re-exported API)
    DEFAULT,
    JetParams,
    JetResult,
    friction_force,
    simulate,
    steady_state,
)

NAME = "scipy-reference"


def time_step_response(voltage: float = 304.0, duration_ms: float = 25.0,
                       t_end_ms: float = 18.0, repeat: int = 5, rtol: float = 1e-8):
    """(median seconds, result) of one step response over ``repeat`` runs."""
    secs = []
    res = None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        res = simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=t_end_ms, rtol=rtol)
        secs.append(time.perf_counter() - t0)
    return statistics.median(secs), res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--voltage", type=float, default=304.0)
    ap.add_argument("--duration", type=float, default=25.0, help="step duration [ms]")
    ap.add_argument("--t-end", type=float, default=None,
                    help="end of the run [ms] (default: duration + 10)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtol", type=float, default=1e-8)
    args = ap.parse_args(argv)
    t_end = args.duration + 10.0 if args.t_end is None else args.t_end

    sec, res = time_step_response(args.voltage, args.duration, t_end, args.repeat, args.rtol)
    print(f"{NAME}: jet injector, spec defaults, {args.voltage} V for {args.duration} ms, "
          f"run to {t_end} ms, DOP853 rtol={args.rtol:g}")
    for key, val in res.summary.items():
        print(f"  {key:34s} {val:12.6f}")
    closed = steady_state(args.voltage)
    print(f"  {'closed-form steady jet speed':34s} {closed['jet_speed_m_s']:12.6f}")
    print(f"  events: {[(round(e.t_ms, 4), e.kind) for e in res.events]}")
    print(f"time per run: {sec * 1e3:.1f} ms (median of {args.repeat}), nfev {res.nfev}, "
          f"segments {res.n_segments}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Named baseline "scipy reference" for the gas injector (paper 001): pure Python + solve_ivp.

The implementation lives in ``tests/reference/gas.py`` (so that the tests can use it as an
independent cross-check); this file puts ``tests/`` on ``sys.path``, re-exports its public API
and times it. It imports nothing from ``jetcore``.

    python benchmarks/reference_gas.py                      # 9 bar chart at 1.0 ... 6.0 ms
    python benchmarks/reference_gas.py --pressure 8 --times 1 2 3 --repeat 5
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

from reference import gas as model  # noqa: E402
from reference.gas import (  # noqa: E402,F401  (re-exported API)
    PAPER,
    GasParams,
    GasResult,
    chart,
    full_open_rate_mg_per_ms,
    injected_mass_mg,
    release_current_A,
    simulate,
)

NAME = "scipy-reference"
DEFAULT_TIMES_MS = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0)


def time_chart_point(injection_time_ms: float, pressure_bar: float = 9.0, repeat: int = 3,
                     rtol: float = 1e-8, atol: float = 1e-10):
    """(mass_mg, median seconds, result) of one chart point over ``repeat`` runs."""
    secs = []
    res = None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        res = simulate(injection_time_ms, pressure_bar, rtol=rtol, atol=atol)
        secs.append(time.perf_counter() - t0)
    return res.injected_mass_mg, statistics.median(secs), res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pressure", type=float, default=9.0, help="absolute pressure [bar]")
    ap.add_argument("--times", type=float, nargs="+", default=list(DEFAULT_TIMES_MS),
                    help="injection times [ms]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-10)
    args = ap.parse_args(argv)

    print(f"{NAME}: gas injector, paper set, A_FO = {PAPER.a_fo_mm2} mm^2, "
          f"{args.pressure} bar, DOP853 rtol={args.rtol:g} atol={args.atol:g}")
    print(f"full-open rate {full_open_rate_mg_per_ms(args.pressure):.5f} mg/ms")
    print(f"{'t_inj [ms]':>10} {'mass [mg]':>12} {'time [ms]':>10} {'segments':>9} {'nfev':>7}")
    total = 0.0
    for tm in args.times:
        m, sec, res = time_chart_point(tm, args.pressure, args.repeat, args.rtol, args.atol)
        total += sec
        print(f"{tm:10.3f} {m:12.6f} {sec * 1e3:10.1f} {res.n_segments:9d} {res.nfev:7d}")
    print(f"mean per chart point: {total / len(args.times) * 1e3:.1f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

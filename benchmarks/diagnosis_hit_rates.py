"""Hit rates of the diagnosis on generated data (issue 6), over many seeds. Not a test: it takes
minutes. Prints, per hidden effect, how often the true effect ranks first, how often the verdict
names it, and how often the model with it is then consistent with the noise; and, on data
without a hidden effect, how often an effect is (wrongly) claimed.

    python benchmarks/diagnosis_hit_rates.py [--seeds N] [--model gas_injector|jet_injector|both]
                                             [--base-spread REL] [--strength K]

``--base-spread REL`` makes the data with a base model whose default free parameters differ from
the model the diagnosis starts from (the paper's) by a seeded factor 1 + REL * U(-1, 1) each: the
bench case, where the diagnosis must also find the base parameters. ``--strength K`` multiplies
every hidden effect's size by K (weaker or stronger than the tests' moderate sizes).

The data are those of tests/test_diagnose.py (gas charts at 9 and 10 bar every 0.1 ms with
std 0.05 mg; jet coil and piston traces every 0.5 ms with std 0.02 mm), the strengths are
jetcore.data.bundled.MODERATE_EFFECTS, as in the tests.
"""

import argparse
import sys
import time

import numpy as np

from jetcore.data.bundled import MODERATE_EFFECTS, hidden_effect_table
from jetcore.diagnose import diagnose
from jetcore.models import registry
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector

GAS_TIMES = np.round(np.arange(1.0, 6.0 + 1e-9, 0.1), 10)
GAS = {**MODERATE_EFFECTS["gas_injector"], None: {}}
JET = {**MODERATE_EFFECTS["jet_injector"], None: {}}


def perturbed(kind, model, spread, seed):
    """``model`` with each default free parameter scaled by 1 + spread * U(-1, 1), within its bounds."""
    if not spread:
        return model
    rng = np.random.default_rng(seed)
    values = {p.name: float(np.clip(model.params[p.name] * (1 + spread * rng.uniform(-1, 1)), p.lower, p.upper))
              for p in registry.kind(kind).default_free() if p.name in model.params}
    return model.with_params(**values)


def rates(kind, table, model, seeds, kw, spread=0.0, strength=1.0):
    extra = f", base parameters spread {100 * spread:g} % from the start" if spread else ""
    extra += f", effect sizes x{strength:g}" if strength != 1.0 else ""
    print(f"\n{kind}: {seeds} seeds per row{extra}")
    print(f"  {'hidden effect':<26} {'ranked first':>13} {'named':>7} {'adequate after':>15} {'seconds/run':>12}")
    for effect, hidden in table.items():
        hidden = {k: v * strength for k, v in hidden.items()}
        first = named = adequate = 0
        t0 = time.perf_counter()
        for s in range(seeds):
            data = hidden_effect_table(kind, hidden, seed=1000 + s, model=perturbed(kind, model, spread, 500 + s), **kw)
            d = diagnose(model, data, top=3 if effect else 1)
            first += d.ranking[0]["effect"] == effect
            named += d.verdict["missing_effect"] == effect
            adequate += bool(d.verdict["adequate_after"])
        dt = (time.perf_counter() - t0) / seeds
        label = effect or "(none: false claims)"
        if effect is None:  # `named` counted the runs that claimed nothing
            print(f"  {label:<26} {'-':>13} {f'{seeds - named}/{seeds}':>7} {f'{adequate}/{seeds}':>15} {dt:12.1f}")
        else:
            print(f"  {label:<26} {f'{first}/{seeds}':>13} {f'{named}/{seeds}':>7} {f'{adequate}/{seeds}':>15} {dt:12.1f}")
        sys.stdout.flush()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--model", choices=["gas_injector", "jet_injector", "both"], default="both")
    ap.add_argument("--base-spread", type=float, default=0.0, metavar="REL")
    ap.add_argument("--strength", type=float, default=1.0, metavar="K")
    a = ap.parse_args()
    if not 0.0 <= a.base_spread < 1.0:
        ap.error(f"--base-spread {a.base_spread} must be in [0, 1)")
    if not a.strength > 0.0:
        ap.error(f"--strength {a.strength} must be > 0")
    if a.model in ("jet_injector", "both"):
        rates("jet_injector", JET, JetInjector.default(), a.seeds, {}, a.base_spread, a.strength)
    if a.model in ("gas_injector", "both"):
        rates("gas_injector", GAS, GasInjector.paper(), a.seeds,
              {"pressures_bar": (9.0, 10.0), "injection_times_ms": GAS_TIMES}, a.base_spread, a.strength)


if __name__ == "__main__":
    main()

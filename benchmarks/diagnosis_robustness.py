"""Benchmark: the diagnosis on data it did not make.

The data come from the independent reference models (``tests/reference``: scipy ``solve_ivp``,
sharing no code with jetcore's Rust models), with

- base parameters drawn uniformly within +-SPREAD (default 5 %) of the defaults: every parameter
  of the model's default free set AND four fixed parameters (gas: g5, the release law's two
  coefficients, Theta+; jet: L, B_af, R, m_c), each case seeded (``reference.cases``);
- one hidden effect (or none) with a size log-uniform over [MIN, MAX] (default 1/4 to 2) times
  its typical size, on a random side where both are allowed;
- bench layouts with the bundled datasets' noise (gas: charts at 8, 9, 10 bar every 0.05 ms,
  303 points, 0.05 mg; jet: coil and piston traces of 25 ms steps at 200, 304 and 400 V every
  0.1 ms over 30 ms, 1806 samples, 0.02 mm).

jetcore then diagnoses each table as a new user would: ``diagnose(default model, data)``, from
the defaults, not from the truth. Printed: a confusion matrix, truth x verdict, with the
categories

- **named right**: the verdict names the hidden effect;
- **named wrong**: it names another effect, or a parameter change as the whole answer while an
  effect is hidden (a confident wrong name: the worst outcome);
- **ambiguous with truth** (sets of at most two, and larger ones separately) / **ambiguous
  without it**;
- **nothing claimed**: no effect named (for data without an effect, the right answer; a
  parameter change named there is counted apart), or parameter changes that the verdict itself
  says leave a misfit no catalogued effect explains (``adequate_after`` false: not the whole
  answer, and no effect is claimed absent).

and the goals: named wrong <= 5 %; named right or ambiguous with the truth in a set of at most
two >= 90 %; claims on data without an effect <= 5 %.

    python benchmarks/diagnosis_robustness.py --seeds 10              # both models (long)
    python benchmarks/diagnosis_robustness.py --model jet --seeds 5
    python benchmarks/diagnosis_robustness.py --cache /tmp/robust      # keep the tables and the results
    python benchmarks/diagnosis_robustness.py --cache /tmp/robust --rescore   # re-read the results only
    python benchmarks/diagnosis_robustness.py --model jet --layout short      # one 304 V step (one 9 bar chart)

With ``--cache DIR`` each table is written once (DIR/tables) and each diagnosis's evidence is
kept (DIR/results.jsonl), so that the confusion matrix can be recomputed (``--rescore``) without
running anything again.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from reference import cases as ref_cases  # noqa: E402

from jetcore.data import Measurements  # noqa: E402
from jetcore.diagnose import diagnose  # noqa: E402
from jetcore.models import registry  # noqa: E402

# Fixed parameters drawn off their defaults too (besides the default free set): constants a bench
# knows least (the jet's coil R, L and mass and the fluid's bulk modulus; the gas's spring and
# ambient-area force g5 and the release law measured on another bench) and, for the gas, the "+"
# branch's Theta+, which jetcore ties to the fitted "-" branch (eqs. 18-21). Geometry a bench
# measures to ~1 % (the jet's piston area and fluid length) stays nominal.
GAS_FIXED = ("g5", "release_i0sq_a2", "release_i0sq_per_bar_a2", "theta_plus")
JET_FIXED = ("coil_inductance_H", "bulk_modulus_Pa", "coil_resistance_ohm", "coil_mass_kg")
#: Measurement layouts: the bench's (reference.cases: gas charts at 8, 9, 10 bar; jet steps at 200,
#: 304, 400 V) and a short one (one 9 bar chart; one 304 V step), where fewer conditions separate
#: fewer rivals.
LAYOUTS = {"bench": {"gas_injector": {}, "jet_injector": {}},
           "short": {"gas_injector": {"pressures_bar": (9.0,)}, "jet_injector": {"steps": ((304.0, 25.0),)}}}
#: The time goals of a diagnosis in the bench layouts, 2 cores.
TIME_GOAL_S = {"gas_injector": 15.0, "jet_injector": 10.0}
CATEGORIES = ("named right", "named wrong", "ambiguous with truth", "ambiguous with truth (3+)",
              "ambiguous without truth", "parameter change", "nothing claimed")


def truth_case(model: str, effect, seed: int, spread: float, size_range) -> dict:
    """The hidden truth of one case (reference.cases.draw_case with jetcore's names)."""
    kind = registry.kind(model)
    names = [p.name for p in kind.default_free()] + list(GAS_FIXED if model == "gas_injector" else JET_FIXED)
    params = [] if effect is None else [(p.name, p.null, p.lower, p.upper, p.scale) for p in kind.effect(effect).params]
    return ref_cases.draw_case(model, seed, names, spread, effect, params, size_range)


def table_for(case: dict, cache: Path | None, workers: int, layout: str = "bench") -> Measurements:
    suffix = "" if layout == "bench" else f"_{layout}"
    key = f"{case['model']}_{case['effect']}_{case['seed']}{suffix}.csv"
    path = None if cache is None else cache / "tables" / key
    if path is not None and path.exists():
        return Measurements.from_frame(pd.read_csv(path), source=str(path))
    frame = ref_cases.case_table(case, workers=workers, **LAYOUTS[layout][case["model"]])
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        frame.to_csv(path, index=False)
    return Measurements.from_frame(frame, source=key)


def evidence(d) -> dict:
    """What the verdict rule needs, to re-score without running again."""
    return {"verdict": d.verdict, "ranking": [{"name": r["candidate"], "kind": r["kind"], "hypothesis": r["hypothesis"],
                                               "against": r["refit"]["against"], "delta_aic": r["refit"]["delta_aic"],
                                               "lr_p_value": r["refit"]["lr_p_value"],
                                               "explained_share": r["refit"]["explained_share"]}
                                              for r in d.ranking]}


def classify(truth, verdict: dict) -> str:
    named = verdict.get("missing_effect")
    ambiguous = [e["name"] for e in verdict.get("ambiguous") or []]
    changes = verdict.get("parameter_changes") or []
    if named is not None:
        return "named right" if named == truth else "named wrong"
    if ambiguous:
        if truth in ambiguous:
            return "ambiguous with truth" if len(ambiguous) <= 2 else "ambiguous with truth (3+)"
        return "ambiguous without truth"
    if changes:
        if truth is None:
            return "parameter change"
        # Parameter changes named as the whole answer (the model adequate with them) while an
        # effect is hidden are a wrong name; changes that leave a misfit the verdict calls
        # unexplained claim nothing about the effects.
        return "nothing claimed" if verdict.get("adequate_after") is False else "named wrong"
    return "nothing claimed"


def report(rows: list) -> None:
    by_model = defaultdict(list)
    for r in rows:
        by_model[r["model"]].append(r)
    for model, items in by_model.items():
        print(f"\n{model}: {len(items)} cases")
        truths = list(dict.fromkeys(str(r["effect"]) for r in items))
        width = max(len(t) for t in truths + ["truth"])
        head = " ".join(f"{c[:22]:>22}" for c in CATEGORIES)
        print(f"  {'truth':<{width}} {head}   s/case")
        total = Counter()
        for t in truths:
            sub = [r for r in items if str(r["effect"]) == t]
            c = Counter(r["category"] for r in sub)
            total.update(c if t != "None" else {})
            secs = np.median([r["seconds"] for r in sub])
            print(f"  {t:<{width}} " + " ".join(f"{c.get(k, 0):>22}" for k in CATEGORIES) + f"   {secs:6.1f}")
        with_effect = [r for r in items if r["effect"] is not None]
        none = [r for r in items if r["effect"] is None]
        n = max(len(with_effect), 1)
        wrong = sum(r["category"] == "named wrong" for r in with_effect)
        good = sum(r["category"] in ("named right", "ambiguous with truth") for r in with_effect)
        claims = sum(r["verdict"].get("missing_effect") is not None for r in none)
        print(f"  hidden effect: named wrong {wrong}/{len(with_effect)} = {100 * wrong / n:.0f} % (goal <= 5 %); "
              f"named right or ambiguous with the truth (<= 2) {good}/{len(with_effect)} = {100 * good / n:.0f} % "
              f"(goal >= 90 %)")
        if none:
            print(f"  no effect: claims {claims}/{len(none)} = {100 * claims / len(none):.0f} % (goal <= 5 %)")
        secs = np.array([r["seconds"] for r in items])
        goal = TIME_GOAL_S[model]
        print(f"  seconds per diagnosis: median {np.median(secs):.1f}, 90th percentile {np.percentile(secs, 90):.1f}, "
              f"max {secs.max():.1f}; under {goal:g} s: {np.sum(secs < goal)}/{len(secs)} (goal: every case)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", choices=["gas", "jet", "both"], default="both")
    ap.add_argument("--seeds", type=int, default=10, help="cases per truth (default 10)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--spread", type=float, default=0.05, help="relative spread of the base parameters (default 0.05)")
    ap.add_argument("--min-size", type=float, default=0.25, help="smallest effect size / typical (default 1/4)")
    ap.add_argument("--max-size", type=float, default=2.0, help="largest effect size / typical (default 2)")
    ap.add_argument("--layout", choices=sorted(LAYOUTS), default="bench",
                    help="bench: charts at 8-10 bar / steps at 200-400 V (default); short: one 9 bar chart / one 304 V step")
    ap.add_argument("--truths", help="comma-separated effects to hide ('none' for no effect; default: all + none)")
    ap.add_argument("--workers", type=int, default=2, help="processes for the reference gas charts (default 2)")
    ap.add_argument("--cache", type=Path, help="keep tables and results here")
    ap.add_argument("--rescore", action="store_true", help="only re-read the results in --cache")
    a = ap.parse_args()
    results_path = None if a.cache is None else a.cache / "results.jsonl"
    done = {}
    if results_path is not None and results_path.exists():
        for line in results_path.read_text().splitlines():
            r = json.loads(line)
            done[(r["model"], str(r["effect"]), r["seed"], r.get("layout", "bench"))] = r
    if a.rescore:
        rows = [r for k, r in done.items() if k[3] == a.layout]
        for r in rows:
            r["category"] = classify(r["effect"], r["verdict"])
        report(rows)
        return 0
    models = {"gas": ["gas_injector"], "jet": ["jet_injector"], "both": ["jet_injector", "gas_injector"]}[a.model]
    rows = []
    for model in models:
        kind = registry.kind(model)
        truths = [e.name for e in kind.effects()] + [None]
        if a.truths:
            wanted = {t.strip() for t in a.truths.split(",")}
            truths = [t for t in truths if (t or "none") in wanted]
        for effect in truths:
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                key = (model, str(effect), seed, a.layout)
                if key in done:
                    rows.append(done[key])
                    continue
                case = truth_case(model, effect, seed, a.spread, (a.min_size, a.max_size))
                data = table_for(case, a.cache, a.workers, a.layout)
                t0 = time.perf_counter()
                d = diagnose(kind.default_model(), data)
                row = {**case, "layout": a.layout, "seconds": time.perf_counter() - t0, **evidence(d)}
                row["category"] = classify(effect, d.verdict)
                rows.append(row)
                print(f"{model} {effect} seed {seed}: {row['category']}: {d.verdict['message'][:150]} "
                      f"({row['seconds']:.1f} s)", flush=True)
                if results_path is not None:
                    results_path.parent.mkdir(parents=True, exist_ok=True)
                    with results_path.open("a") as fh:
                        fh.write(json.dumps(row, default=float) + "\n")
    report(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The README's main job (``jetcore demo``): each stage prints what it found and writes a figure."""

from __future__ import annotations

import os
import sys

import numpy as np


def _progress(msg: str, show: bool) -> None:
    if show:
        sys.stderr.write(f"[jetcore demo] {msg}\n")
        sys.stderr.flush()


def bouncing_ball_stage(out_dir: str, show_progress: bool) -> None:
    """Event layer check: impact times of a bouncing ball against the exact ones."""
    from jetcore.oscillator import bouncing_ball, bouncing_ball_exact

    _progress("bouncing ball: DOPRI5 with exact event location vs the exact solution", show_progress)
    h0, e = 10.0, 0.8
    run = bouncing_ball(h0, e)
    exact = bouncing_ball_exact(h0, e, 9.81, 8)
    got = run.times_of("impact_lower")[:8]
    print("Bouncing ball (h0 = 10 m, e = 0.8): impact times [s]")
    for k, (t, te) in enumerate(zip(got, exact["impact_times"]), 1):
        print(f"  {k}: {t:.12f}   exact {te:.12f}   error {t - te:+.1e}")
    print(f"  rest at {run.times_of('rest_lower')[0]:.9f} s, exact {exact['rest_time']:.9f} s")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(run.t, run.x, lw=1)
    ax.plot(exact["impact_times"], np.zeros_like(exact["impact_times"]), "rx", label="exact impact times")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("height [m]")
    ax.set_title("Bouncing ball, e = 0.8: rest at t1 (1+e)/(1-e)")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out_dir, "bouncing_ball.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    _progress(f"wrote {path}", show_progress)


def diagnosis_stage(out_dir: str, show_progress: bool, dataset: str = "gas_eddy_lag") -> None:
    """The reason jetcore exists: on bench data with a hidden effect, fit the base model, show
    where it fails, rank the candidate effects, add the winner and watch the error fall."""
    from jetcore.datasets import BUNDLED, bundled
    from jetcore.diagnose import add_effect, diagnose, plot_diagnosis, plot_improvement
    from jetcore.gas import GasInjector

    data = bundled(dataset)
    say = (lambda s: _progress(s, True)) if show_progress else None
    _progress(f"diagnosis of the bundled dataset {dataset!r} ({len(data)} rows, "
              f"{len(data.experiments())} injections at 8/9/10 bar, std 0.05 mg)", show_progress)
    model = GasInjector.paper()
    d = diagnose(model, data, progress=say)
    b = d.baseline
    print(f"\nDiagnosis of {dataset}: the paper's model fitted to the chart")
    print(f"  base fit: RMS {b['rms']:.3f} mg, chi2/dof {b['chi2_per_dof']:.2f} (p = {b['p_value']:.2g}): "
          f"{'consistent with noise' if b['adequate'] else 'fails beyond the measurement noise'}")
    for r in b["regions"][:4]:
        print(f"  where it fails: {r['description']}")
    print("  candidate effects, best first:")
    for r in d.ranking[:4]:
        ref = r["refit"]
        tail = f" -> refit chi2/dof {ref['chi2_per_dof']:.2f}" if ref else ""
        print(f"    {r['effect']:<24} score test p = {r['p_value']:.2g}, screen chi2 drop "
              f"{r['screen_chi2_drop']:.3g}{tail}")
    print(f"  verdict: {d.verdict['message']}")
    plot_diagnosis(d, os.path.join(out_dir, "diagnosis_base_fit.png"))
    winner = d.verdict["missing_effect"]
    if winner:
        imp = add_effect(model, data, winner, progress=say)
        a = imp.diagnosis_after
        print(f"\nAdding {winner}: chi2/dof {b['chi2_per_dof']:.2f} -> {a['chi2_per_dof']:.2f}, "
              f"RMS {b['rms']:.3f} -> {a['rms']:.3f} mg; truth of this dataset: {BUNDLED[dataset][1]}")
        for mb, ma in list(zip(imp.metrics_before, imp.metrics_after))[:6]:
            print(f"    {mb['label']:<58} RMS {mb['rms']:.3f} -> {ma['rms']:.3f}")
        path = plot_improvement(imp, os.path.join(out_dir, "diagnosis_error_falls.png"))
        _progress(f"wrote {path}", show_progress)


def run(out_dir: str = "jetcore-demo", show_progress: bool = True) -> int:
    os.makedirs(out_dir, exist_ok=True)
    from jetcore.cli_models import charts_stage, jet_stage

    bouncing_ball_stage(out_dir, show_progress)
    charts_stage(out_dir, show_progress)
    jet_stage(out_dir, show_progress)
    diagnosis_stage(out_dir, show_progress)
    _progress(f"figures are in {os.path.abspath(out_dir)}", show_progress)
    return 0

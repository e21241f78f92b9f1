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


def run(out_dir: str = "jetcore-demo", show_progress: bool = True) -> int:
    os.makedirs(out_dir, exist_ok=True)
    bouncing_ball_stage(out_dir, show_progress)
    return 0

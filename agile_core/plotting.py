"""Figures like the paper's Fig. 8: G per robot along the path, one panel per projection plane."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from agile_core.recording import COLORS


def aif_details(run):
    """The AIF arrays behind a run (cached on the run), or None for evaluators without them.

    The threshold evaluator wraps a scoring evaluator as ``inner``; its details are the inner's.
    """
    if "aif" not in run.extras:
        ev = run.evaluator
        fn = getattr(ev, "details", None) or getattr(getattr(ev, "inner", None), "details", None)
        run.extras["aif"] = fn(run.nominal_world, run.candidates) if fn else None
    return run.extras["aif"]


def step_scores(run) -> dict[str, np.ndarray]:
    """{robot: (n_planes, n_steps - 1)} G per policy step and plane; {} if the evaluator has none."""
    d = aif_details(run)
    return {} if d is None else {name: d.G_step[i] for i, name in enumerate(d.robots)}


def step_beliefs(run) -> dict[str, np.ndarray]:
    """{robot: (n_planes, n_steps - 1, N, N)} the state belief at the end of each policy step; {} if none."""
    d = aif_details(run)
    if d is None or d.belief is None:
        return {}
    grids = d.step_beliefs()  # (R, 2, n-1, N, N)
    return {name: grids[i] for i, name in enumerate(d.robots)}


def plot_runs(runs: Sequence, path: Path) -> None:
    """One row per task, one column per plane: G per step for every feasible robot (PNG, atomic)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, axes = plt.subplots(len(runs), 2, figsize=(11, 3.2 * len(runs)), squeeze=False, sharex="row")
    for row, run in zip(axes, runs):
        series = step_scores(run)
        names = [r.spec.name for r in run.robots]
        for p, ax in enumerate(row):
            for name, g in series.items():
                color = np.array(COLORS[names.index(name) % len(COLORS)]) / 255
                style = "-" if name == run.report.chosen else "--"
                ax.plot(np.arange(1, g.shape[1] + 1), g[p], style, color=color, label=name)
            ax.set_title(f"{run.report.task} — plane {p} (normal = PC{p + 1})")
            ax.set_xlabel("path step τ")
            ax.set_ylabel("G_τ (risk + ambiguity)")
            ax.grid(alpha=0.3)
            if not series:
                ax.text(0.5, 0.5, f"evaluator '{run.report.evaluator}' has no per-step G", ha="center",
                        transform=ax.transAxes)
            elif p == 0:
                ax.legend(title=f"chosen: {run.report.chosen}")
    fig.tight_layout()
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)

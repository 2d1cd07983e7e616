"""Figures like the paper's Fig. 8: G per robot along the path, one panel per projection plane."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from agile_core import boundary
from agile_core.atomic import atomic_output
from agile_core.colors import COLORS
from agile_core.interfaces import BeliefEvaluator, StepEvaluator


def step_scores(run) -> dict[str, np.ndarray]:
    """{robot: (n_planes, n_steps - 1)} the evaluator's per-step values summed per policy step; {} if it has none.

    Evaluators opt in through :class:`agile_core.interfaces.StepEvaluator` (cached on the run).
    """
    if "step_scores" not in run.extras:
        out: dict[str, np.ndarray] = {}
        ev = run.evaluator
        if isinstance(ev, StepEvaluator):
            steps = boundary.call_plugin(f"evaluator '{run.report.evaluator}' step_scores", ev.step_scores,
                                         run.nominal_world, run.candidates, run.context)
            n = len(run.nominal_world) - 1
            for c, vals in zip(run.candidates, steps.values):
                if vals is None:
                    continue
                vals = np.asarray(vals, dtype=float)  # (n_planes, n_columns)
                per_step = np.zeros((vals.shape[0], n))
                cols = np.asarray(steps.policy_step, dtype=np.intp)
                for p in range(vals.shape[0]):
                    np.add.at(per_step[p], cols, vals[p])
                out[c.name] = per_step
        run.extras["step_scores"] = out
    return run.extras["step_scores"]


def step_beliefs(run) -> dict[str, np.ndarray]:
    """{robot: (n_planes, n_steps - 1, N, N)} the state belief at the end of each policy step; {} if none."""
    if "step_beliefs" not in run.extras:
        ev = run.evaluator
        out = {}
        if isinstance(ev, BeliefEvaluator):
            out = boundary.call_plugin(f"evaluator '{run.report.evaluator}' step_beliefs", ev.step_beliefs,
                                       run.nominal_world, run.candidates, run.context)
        run.extras["step_beliefs"] = out
    return run.extras["step_beliefs"]


def plot_runs(runs: Sequence, path: Path, assigned: dict[str, str | None] | None = None) -> None:
    """One row per task, one column per plane: G per step for every feasible robot (PNG, atomic).

    ``assigned`` {task: robot} (``agile allocate --assign``): see :func:`figure`.
    """
    import matplotlib.pyplot as plt

    fig = figure(runs, assigned)
    try:
        with atomic_output(Path(path)) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)


def panel_robot(run, assigned: dict[str, str | None] | None) -> tuple[str | None, str]:
    """(the robot a task's panels draw solid, their label): the plan's robot with ``assigned``, else the chosen."""
    best = run.report.chosen
    if assigned is None:
        return best, f"chosen: {best or 'nobody'}"
    robot = assigned.get(run.report.task)
    return robot, f"assigned: {robot or 'nobody'}" + (f" (individual best: {best})" if best != robot else "")


def figure(runs: Sequence, assigned: dict[str, str | None] | None = None):
    """The matplotlib figure of :func:`plot_runs` (the caller closes it).

    Each panel's title names the task and the robot it marks (solid line): with ``assigned`` {task: robot}
    the robot the assignment plan gave that task, else the task's individual best.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # One panel per row of the evaluator's per-step values: the AIF's two planes, a single row for others.
    n_rows = [max((g.shape[0] for g in step_scores(run).values()), default=2) for run in runs]
    n_cols = max(n_rows, default=2)
    fig, axes = plt.subplots(len(runs), n_cols, figsize=(5.5 * n_cols, 3.2 * len(runs)), squeeze=False,
                             sharex="row")
    for row, run, n_used in zip(axes, runs, n_rows):
        series = step_scores(run)
        names = [r.spec.name for r in run.robots]
        marked, label = panel_robot(run, assigned)
        aif = run.report.evaluator == "aif"
        for ax in row[n_used:]:
            ax.set_visible(False)
        for p, ax in enumerate(row[:n_used]):
            for name, g in series.items():
                color = np.array(COLORS[names.index(name) % len(COLORS)]) / 255
                style = "-" if name == marked else "--"
                ax.plot(np.arange(1, g.shape[1] + 1), g[p], style, color=color, label=name)
            where = f"plane {p} (normal PC{p + 1})" if aif else (f"row {p}" if n_used > 1 else run.report.evaluator)
            ax.set_title(f"{run.report.task} · {where} · {label.split(' (')[0]}", fontsize=9)
            ax.set_xlabel("path step τ")
            ax.set_ylabel("G_τ (risk + ambiguity)" if aif else "score per step")
            ax.grid(alpha=0.3)
            if not series:
                ax.text(0.5, 0.5, f"evaluator '{run.report.evaluator}' has no per-step G", ha="center",
                        transform=ax.transAxes)
            elif p == 0:
                ax.legend(title=label)
    fig.tight_layout()
    return fig

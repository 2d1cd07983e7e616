"""Does the evaluator's ranking predict the physics? (the ``agile validate`` engine)

For every robot: the evaluator's score (lower is better) and the physics
figures from :func:`agile_physics.simulate.simulate_robot`, the ranking by
each, Kendall's τ between them (``scipy.stats.kendalltau``, τ-b), and whether
the evaluator's chosen robot is the physics' best.

The physics figure that ranks robots is :data:`RANK_METRIC`, the median over
runs of the contact force while the object is held at the assembled pose:
the quasi-static Hooke's-law force ``k · Δx`` the evaluator's
force-normalized displacement stands for. Peak (impact-dominated) and
time-mean forces are reported beside it, with their own τ.

A validation in which no robot touched the part in any run, or in which the
physics figure is the same for every robot (e.g. all zero), has nothing to
predict: it is *inconclusive* and never counts as agreement. When several
robots tie for the physics' best, the evaluator agrees if it chose one of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import kendalltau

from agile_physics.simulate import PhysicsOptions, RobotSimulation, simulate_robot

RANK_METRIC = "hold_contact_force_n"
TIE_N = 1e-3  # physics figures closer than this (N) do not rank robots apart
ALSO_REPORTED = ("peak_contact_force_n", "mean_contact_force_n", "rms_deviation_mm")


def _tau(x: list, y: list) -> float | None:
    pairs = [(a, b) for a, b in zip(x, y) if a is not None and b is not None and np.isfinite(a) and np.isfinite(b)]
    if len(pairs) < 2:
        return None
    a, b = zip(*pairs)
    if len(set(a)) < 2 or len(set(b)) < 2:
        return None
    tau = kendalltau(a, b).statistic
    return None if not np.isfinite(tau) else float(tau)


def _ranks(values: list) -> list[int | None]:
    """1 = best (lowest); None stays None."""
    idx = [i for i, v in enumerate(values) if v is not None and np.isfinite(v)]
    order = sorted(idx, key=lambda i: values[i])
    out: list[int | None] = [None] * len(values)
    for r, i in enumerate(order, 1):
        out[i] = r
    return out


@dataclass
class Validation:
    task: str
    evaluator: str
    rows: list[dict] = field(default_factory=list)
    chosen: str | None = None
    physics_best: str | None = None
    physics_best_tied: list = field(default_factory=list)  # every robot within TIE_N of the best
    kendall_tau: float | None = None
    kendall_tau_by: dict = field(default_factory=dict)
    agrees: bool = False
    verdict: str = "inconclusive"  # "agrees" | "disagrees" | "inconclusive"
    note: str = ""
    options: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "task": self.task,
            "evaluator": self.evaluator,
            "rank_metric": RANK_METRIC,
            "chosen": self.chosen,
            "physics_best": self.physics_best,
            "physics_best_tied": self.physics_best_tied,
            "kendall_tau": self.kendall_tau,
            "kendall_tau_by": self.kendall_tau_by,
            "agrees": self.agrees,
            "verdict": self.verdict,
            "note": self.note,
            "options": self.options,
            "robots": self.rows,
        }


def compare(task: str, evaluator: str, scores, sims: list[RobotSimulation], options: dict | None = None) -> Validation:
    """Put evaluator scores (agile Score list) and physics results side by side (pure; no simulation)."""
    rows = []
    for sc, sim in zip(scores, sims):
        s = sim.summary()
        feasible = bool(sc.feasible and sim.feasible)
        rows.append({
            "robot": sim.robot,
            "feasible": feasible,
            "reasons": list(dict.fromkeys([*sc.reasons, *sim.reasons])),
            "score": sc.score if feasible else None,
            "probability": sc.probability if feasible else None,
            "stiffness_n_per_m": sim.stiffness_n_per_m,
            "repeatability_mm": sim.repeatability_mm,
            **{k: s[k] for k in ("runs", "stable_runs", "unstable_runs", "touched_runs", "success_rate",
                                 RANK_METRIC, *ALSO_REPORTED)},
        })
    feas = [r for r in rows if r["feasible"]]
    score_vals = [r["score"] for r in rows]
    phys_vals = [r[RANK_METRIC] if r["feasible"] else None for r in rows]
    for r, a, b in zip(rows, _ranks(score_vals), _ranks(phys_vals)):
        r["rank_evaluator"], r["rank_physics"] = a, b
    v = Validation(task=task, evaluator=evaluator, rows=rows, options=options or {})
    scored = [r for r in feas if r["score"] is not None and np.isfinite(r["score"])]
    v.chosen = min(scored, key=lambda r: r["score"])["robot"] if scored else None
    measured = [r for r in feas if r[RANK_METRIC] is not None]
    if measured:
        best = min(r[RANK_METRIC] for r in measured)
        v.physics_best_tied = [r["robot"] for r in measured if r[RANK_METRIC] <= best + TIE_N]
        v.physics_best = v.physics_best_tied[0]
    v.kendall_tau = _tau(score_vals, phys_vals)
    v.kendall_tau_by = {m: _tau(score_vals, [r[m] if r["feasible"] else None for r in rows]) for m in ALSO_REPORTED}
    touched = sum((r["touched_runs"] or 0) for r in feas)
    if not feas:
        v.note = "no robot can reach the path: nothing to validate"
    elif touched == 0:
        v.note = "no robot touched the part in any run: the forces are all zero and predict nothing"
    elif len(measured) < 2:
        v.note = "fewer than two robots have physics figures: no ranking to compare"
    elif len(v.physics_best_tied) == len(measured):
        v.note = (f"every robot has the same {RANK_METRIC} (within {TIE_N:g} N): "
                  "the physics does not rank them, so there is nothing to agree with")
    else:
        v.agrees = v.chosen in v.physics_best_tied
        if v.agrees:
            v.physics_best = v.chosen
        v.verdict = "agrees" if v.agrees else "disagrees"
    return v


def validate(
    cell,
    task_name: str,
    *,
    evaluator: str = "aif",
    target_pose=None,
    runs: int = 5,
    seed: int = 0,
    options: PhysicsOptions = PhysicsOptions(),
    nominal=None,
    progress=None,
) -> Validation:
    """Allocate ``task_name`` on ``cell`` (an ``agile_core.cell.Cell``), simulate every feasible robot, compare."""
    run = cell.run(task_name, evaluator=evaluator, target_pose=target_pose, nominal=nominal)
    nominal_part = nominal if nominal is not None else run.task.nominal_path()
    sims = []
    for robot, model, path, score in zip(run.robots, run.models, run.paths, run.scores):
        if progress:
            progress(robot.spec.name)
        sims.append(simulate_robot(run.task, robot.spec, model, run.T_world_part, runs=runs, seed=seed,
                                   options=options, robot_path=path, nominal=nominal_part))
    opts = {"runs": runs, "seed": seed, **{k: getattr(options, k) for k in options.__dataclass_fields__}}
    return compare(run.task.name, evaluator, run.scores, sims, opts)

"""Assign several tasks to the robots of a cell on a score matrix (pure math).

Lower score is better. Infeasible pairs (NaN or inf) are never assigned. The
plan first maximizes the number of tasks that get a robot, then minimizes the
total score of those that do; with ``capacity > 1`` a robot may take up to that
many tasks (its column is repeated).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment


@dataclass(frozen=True)
class Plan:
    robot_of_task: list[int | None]  # per task: robot column index, or None if unassigned
    total_score: float  # sum over assigned tasks


def assign(scores: np.ndarray, capacity: int = 1) -> Plan:
    """scores (n_tasks, n_robots), NaN/inf = infeasible -> optimal Plan."""
    scores = np.asarray(scores, dtype=float)
    if scores.ndim != 2:
        raise ValueError(f"score matrix must be 2-D (tasks × robots), got shape {scores.shape}")
    if capacity < 1:
        raise ValueError(f"capacity must be ≥ 1 task per robot, got {capacity}")
    n_tasks, n_robots = scores.shape
    if n_tasks == 0 or n_robots == 0:
        return Plan([None] * n_tasks, 0.0)
    feasible = np.isfinite(scores)
    cost = np.repeat(np.where(feasible, scores, 0.0), capacity, axis=1)  # (n_tasks, n_robots*capacity)
    ok = np.repeat(feasible, capacity, axis=1)
    # A penalty larger than any possible sum of feasible costs makes the solver
    # maximize the number of feasible matches first, then minimize their total.
    span = np.abs(cost[ok]).sum() if ok.any() else 0.0
    penalty = 2.0 * span + 1.0
    cost = np.where(ok, cost, penalty)
    rows, cols = linear_sum_assignment(cost)
    robot_of_task: list[int | None] = [None] * n_tasks
    total = 0.0
    for r, c in zip(rows, cols):
        if ok[r, c]:
            robot_of_task[r] = int(c // capacity)
            total += float(scores[r, c // capacity])
    return Plan(robot_of_task, total)


def unassigned_reasons(scores: np.ndarray, robot_names: Sequence[str], plan: Plan, capacity: int) -> list[str | None]:
    """Per task, why ``plan`` left it without a robot (None where it got one): no robot can do it, or too few places.

    ``scores`` (n_tasks, n_robots) as given to :func:`assign`; the fix named is the smallest capacity that places
    every task some robot can do (more cannot place more).
    """
    S = np.asarray(scores, dtype=float)
    names = list(robot_names)
    n_tasks, n_robots = S.shape
    if all(j is not None for j in plan.robot_of_task):
        return [None] * n_tasks
    doable = int(np.isfinite(S).any(axis=1).sum())
    need = next((c for c in range(capacity + 1, max(n_tasks, capacity + 1) + 1)
                 if sum(j is not None for j in assign(S, c).robot_of_task) == doable), None)
    fix = f"; pass --capacity {need}" if need else ""
    out: list[str | None] = []
    for i, j in enumerate(plan.robot_of_task):
        able = [names[k] for k in np.flatnonzero(np.isfinite(S[i]))]
        if j is not None:
            out.append(None)
        elif not able:
            out.append("no robot can do it (see its reasons above)")
        elif n_tasks > n_robots * capacity and len(able) == n_robots:  # too few places anywhere
            out.append(f"{n_tasks} tasks, {n_robots} robot{'s' if n_robots != 1 else ''} × capacity {capacity}{fix}")
        else:
            out.append(f"{', '.join(able)} can do it but already take{'s' if len(able) == 1 else ''} {capacity} "
                       f"task{'s' if capacity != 1 else ''}{fix}")
    return out

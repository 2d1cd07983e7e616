"""Allocation: warm end-to-end allocation, and many tasks × many robots.

1. Warm allocation of each shipped task among the 3 paper robots (robot models
   built, policy/nominal path loaded, imports done, the robots' IK paths of the
   task in the cell's path cache): median of ``Cell.run`` = realization + AIF EFE
   + choice; and the same with the IK solved again (the cache cleared each time).
2. 100 tasks × 20 robots (synthetic nominal paths, Δx from catalogue-like
   stiffness/repeatability; IK not involved): AIF scores for every pair, then the
   joint assignment with a capacity of 5 tasks per robot; growth curve printed.
3. The peer for the assignment step is the integer program a user would write
   with scipy.optimize.milp (HiGHS) on the same score matrix; both must reach
   the same optimal total. The JSON line compares the two assignment solvers.
"""

from __future__ import annotations

import json
import time

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp

from agile_core.cell import Cell
from agile_core.assign import assign
from agile_core.interfaces import Candidate, NominalPath
from agile_core.deviation import force_normalized_dx_m
from agile_core.registry import default_registry
from agile_core.robot_spec import RobotSpec
from timing import median_time


def synthetic_path(seed: int, n: int = 60) -> NominalPath:
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n)
    start = rng.uniform(-0.02, 0.02, 3) + [0, 0, 0.05]
    pos = (1 - s)[:, None] * start + s[:, None] * [0, 0, -0.02] + rng.normal(0, 2e-5, (n, 3))
    return NominalPath(f"t{seed}", "0" * 64, s * 6, pos + [0.0, 0.0, 0.1], np.tile([1.0, 0, 0, 0], (n, 1)), "world")


def synthetic_robots(n: int, n_points: int, seed: int = 0) -> list[Candidate]:
    rng = np.random.default_rng(seed)
    k = rng.uniform(1000, 3000, n)
    x_mm = rng.uniform(0.03, 0.2, n)
    dx = force_normalized_dx_m(k, x_mm * 1e-3)
    return [
        Candidate(RobotSpec(name=f"r{i}", model="robosuite:Panda", stiffness_n_per_m=k[i], repeatability_mm=x_mm[i]),
                  None, np.full(n_points, dx[i]))
        for i in range(n)
    ]


def score_matrix(n_tasks: int, n_robots: int) -> np.ndarray:
    ev = default_registry().evaluator("aif")
    S = np.empty((n_tasks, n_robots))
    for t in range(n_tasks):
        nominal = synthetic_path(t)
        S[t] = [s.score for s in ev.evaluate(nominal, synthetic_robots(n_robots, len(nominal)))]
    return S


def milp_assign(S: np.ndarray, capacity: int) -> float:
    """Min-cost assignment with every task assigned once and ≤ capacity tasks per robot."""
    n_t, n_r = S.shape
    c = S.ravel()
    rows = np.kron(np.eye(n_t), np.ones(n_r))  # each task exactly once
    cols = np.kron(np.ones(n_t), np.eye(n_r))  # each robot ≤ capacity
    res = milp(c, integrality=np.ones_like(c), bounds=Bounds(0, 1),
               constraints=[LinearConstraint(rows, 1, 1), LinearConstraint(cols, 0, capacity)])
    if not res.success:
        raise RuntimeError(res.message)
    return float(res.fun)


def main() -> None:
    cell = Cell(["panda", "ur5e", "iiwa"])
    for task in ("peg_in_hole", "screwing", "connector_insertion"):
        n_points = cell.run(task).report.path_points
        warm = median_time(lambda task=task: cell.run(task), repeats=15)

        def with_ik(task=task):
            cell._paths.clear()
            cell.run(task)

        ik = median_time(with_ik, repeats=7)
        print(f"warm allocation, {task} ({n_points} points) among 3 robots: median {warm * 1e3:.1f} ms "
              f"(target ≤ 50 ms); with the IK solved again {ik * 1e3:.1f} ms")

    print("many tasks × many robots (AIF scores + assignment, capacity 5):")
    print(f"{'tasks':>6} {'robots':>6} {'score s':>9} {'assign ms':>10}")
    for n_t, n_r in [(10, 5), (25, 10), (50, 20), (100, 20)]:
        t = time.perf_counter()
        S = score_matrix(n_t, n_r)
        t_score = time.perf_counter() - t
        t_assign = median_time(lambda S=S: assign(S, capacity=5), repeats=5)
        print(f"{n_t:>6} {n_r:>6} {t_score:>9.2f} {t_assign * 1e3:>10.2f}")

    ours = median_time(lambda: assign(S, capacity=5), repeats=15)
    peer = median_time(lambda: milp_assign(S, capacity=5), repeats=5)
    plan = assign(S, capacity=5)
    total_milp = milp_assign(S, capacity=5)
    assert abs(plan.total_score - total_milp) <= 1e-6 * max(1.0, abs(total_milp)), (plan.total_score, total_milp)
    print(json.dumps({
        "bench": "allocate",
        "ours": round(ours * 1e3, 3),
        "peer": round(peer * 1e3, 3),
        "unit": "ms",
        "ratio": round(peer / ours, 2),
        "better": "lower",
        "notes": (f"100 tasks x 20 robots assignment, capacity 5: linear_sum_assignment vs scipy.optimize.milp, "
                  f"same optimum {plan.total_score:.6g}; warm 1-task x 3-robot allocation {warm * 1e3:.1f} ms"),
    }))


if __name__ == "__main__":
    main()

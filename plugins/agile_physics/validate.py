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

from dataclasses import dataclass, field, replace
from typing import Any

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


@dataclass(frozen=True)
class SimulationItem:
    """One robot's Monte Carlo runs: the unit of work an executor sends to a worker (picklable)."""

    task: str
    robot: Any  # agile_core.robots.LoadedRobot
    T_world_part: np.ndarray  # (4, 4)
    runs: int
    seed: int
    options: PhysicsOptions
    robot_path: Any  # RobotPath (the driver's IK) or None
    nominal: Any  # NominalPath, part frame
    first_run: int = 0  # this item does runs [first_run, last_run) of the robot's seeded runs
    last_run: int | None = None


_WORKER_CACHE: dict[tuple, Any] = {}  # per process: ("task", name) / ("model", spec json) -> object


def simulate_item(item: SimulationItem) -> RobotSimulation:
    """Run one item; a worker builds the task and robot model from the default registry (once per process)."""
    from agile_core.registry import default_registry

    if ("task", item.task) not in _WORKER_CACHE:
        _WORKER_CACHE[("task", item.task)] = default_registry().task(item.task)
    task = _WORKER_CACHE[("task", item.task)]
    key = ("model", item.robot.spec.model_dump_json())
    if key not in _WORKER_CACHE:
        _WORKER_CACHE[key] = default_registry().robot_model(item.robot.spec)
    return simulate_robot(task, item.robot.spec, _WORKER_CACHE[key], item.T_world_part, runs=item.runs,
                          seed=item.seed, options=item.options, robot_path=item.robot_path, nominal=item.nominal,
                          run_slice=slice(item.first_run, item.last_run))


def warm_worker() -> None:
    """Import the physics stack and build the registry in a fresh worker while the driver allocates."""
    from agile_core.registry import default_registry

    default_registry()


def _split(item: SimulationItem, chunks: int) -> list[SimulationItem]:
    """``item``'s runs in ``chunks`` consecutive slices (same seeds: run i is run i wherever it runs)."""
    if not (item.robot_path is not None and item.robot_path.feasible) or chunks <= 1:
        return [item]
    edges = np.linspace(0, item.runs, min(chunks, item.runs) + 1).round().astype(int)
    return [replace(item, first_run=int(a), last_run=int(b)) for a, b in zip(edges[:-1], edges[1:])]


def _chunks(workers: int, items: list[SimulationItem]) -> int:
    """Slices per robot: >= 4 items per worker, and a multiple of the workers so the last round is full."""
    n = sum(1 for it in items if it.robot_path is not None and it.robot_path.feasible)
    if workers <= 1 or n == 0:
        return 1
    c = -(-4 * workers // n)
    while (n * c) % workers and c < max(it.runs for it in items):
        c += 1
    return c


def _merge(parts: list[RobotSimulation]) -> RobotSimulation:
    sim = replace(parts[0], runs=[r for p in parts for r in p.runs])
    if any(not p.feasible for p in parts):  # a chunk whose worker died: the robot is reported failed
        bad = next(p for p in parts if not p.feasible)
        sim.feasible, sim.reasons, sim.runs = False, bad.reasons, []
    return sim


def _failed(item: SimulationItem, reason: str) -> RobotSimulation:
    spec = item.robot.spec
    return RobotSimulation(item.task, spec.name, spec.stiffness_n_per_m, spec.repeatability_mm, False,
                           [f"simulation failed: {reason}"])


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
    executor=None,
) -> Validation:
    """Allocate ``task_name`` on ``cell`` (an ``agile_core.cell.Cell``), simulate every feasible robot, compare.

    ``executor`` (``agile_core.executor``; default in-process) runs the robots' simulations: the
    figures are the same under every executor, a robot whose worker died is reported infeasible.
    """
    from agile_core.executor import LocalExecutor

    run = cell.run(task_name, evaluator=evaluator, target_pose=target_pose, nominal=nominal)
    nominal_part = nominal if nominal is not None else run.task.nominal_path()
    items = []
    for robot, model, path in zip(run.robots, run.models, run.paths):
        _WORKER_CACHE[("model", robot.spec.model_dump_json())] = model  # in-process items reuse the cell's models
        items.append(SimulationItem(run.task.name, robot, run.T_world_part, runs, seed, options, path, nominal_part))
    _WORKER_CACHE[("task", run.task.name)] = run.task
    if progress:
        for robot in run.robots:
            progress(robot.spec.name)
    executor = executor or LocalExecutor()
    split = [_split(it, _chunks(executor.workers, items)) for it in items]
    flat = [part for parts in split for part in parts]
    done = iter(zip(flat, executor.map(simulate_item, flat)))
    sims = [_merge([o.value if o.ok else _failed(p, o.error) for p, o in (next(done) for _ in parts)])
            for parts in split]
    opts = {"runs": runs, "seed": seed, **{k: getattr(options, k) for k in options.__dataclass_fields__}}
    return compare(run.task.name, evaluator, run.scores, sims, opts)

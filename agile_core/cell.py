"""Allocation end to end: nominal path -> measured part pose -> every robot's context -> evaluate -> choose.

``Cell`` keeps what is expensive to build (robot kinematic models, evaluators)
so a warm allocation is only IK plus evaluation. ``allocate()`` is the one-call
Python API mirroring ``agile allocate``.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from agile_core import boundary
from agile_core.assign import assign, unassigned_reasons
from agile_core.deviation import (Fit, ALIASES, CONTACT_FRICTION, DEFAULT_LOCALIZATION_MM, DEFAULT_MODEL,
                                  MODELS as REALIZATIONS, LateralRegion, outcome_samples, realize_details, reference_dx_m)
from agile_core.errors import AgileError, PluginError, UnknownNameError, UsageError
from agile_core.free_region import ledges, lateral_region
from agile_core.geometry import parse_target_pose, yaw_deg
from agile_core.interfaces import Candidate, EvaluationContext, NominalPath, RobotPath, Score
from agile_core.path_timing import DEFAULT_SPEED_LIMIT_M_PER_S, path_times_s
from agile_core.registry import Registry, default_registry
from agile_core.report import AllocationReport, AssignmentEntry, AssignmentReport, RobotReport, TargetPose
from agile_core.robot_context import DEFAULT_TARGET_POSE, reach_nominal, target_pose_matrix
from agile_core.robots import LoadedRobot, load_robots, select_robots


PATH_CACHE_SIZE = 64  # solved paths a cell keeps (a task among a few robots at a few target poses)


class BoundedCache(OrderedDict):
    """A dict that forgets its oldest entries beyond ``size``."""

    def __init__(self, size: int):
        super().__init__()
        self.size = size

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        while len(self) > self.size:
            self.popitem(last=False)


def default_T_world_part() -> np.ndarray:
    """(4, 4) the part pose of DEFAULT_TARGET_POSE."""
    return parse_target_pose(DEFAULT_TARGET_POSE)


@dataclass
class TaskRun:
    """Everything one task's allocation computed: the report plus the arrays behind it."""

    task: Any
    T_world_part: np.ndarray  # (4, 4)
    nominal_world: NominalPath
    robots: list[LoadedRobot]
    models: list[Any]
    paths: Sequence[RobotPath | None]
    candidates: list[Candidate]
    scores: list[Score]
    evaluator: Any
    report: AllocationReport
    context: EvaluationContext | None = None
    extras: dict[str, Any] = field(default_factory=dict)


def nominal_for(task, policy: Path | None = None, registry: Registry | None = None) -> NominalPath:
    """The task's shipped nominal path, or the reversed rollout of ``policy`` (a policy file for this task)."""
    if policy is None:
        return task.nominal_path()
    policy = Path(policy)
    if not policy.is_file():
        raise AgileError(f"--policy {policy}: no such file")
    path = (registry or default_registry()).nominal_from_policy(task, policy)
    if not isinstance(path, NominalPath) or path.frame != "part":
        raise AgileError(f"--policy {policy}: the learning plugin returned {type(path).__name__}, "
                         "not a NominalPath in the part frame")
    return path


def task_fit(task, nominal_part: NominalPath, clearance_m: float, T_world_part: np.ndarray) -> Fit | None:
    """The fit the nominal path goes into: its depth below the part's mouth (part frame: mouth at z = 0, +z out)."""
    if nominal_part.frame != "part":
        return None
    T_pa = np.asarray(boundary.call_plugin(f"task '{task.name}' T_part_assembled", lambda: task.T_part_assembled))
    tol = float(boundary.call_plugin(f"task '{task.name}' success_tolerance_m", lambda: task.success_tolerance_m))
    R_world_part = np.asarray(T_world_part, dtype=float)[:3, :3]
    region = ledges_in = None
    if np.isfinite(clearance_m) and clearance_m > 0:  # what the task's geometry allows, probed (free_region)
        geoms = boundary.call_plugin(f"task '{task.name}' geoms()", task.geoms)
        region = fit_region(geoms, T_pa, clearance_m, tol)
        ledges_in = ledges(geoms, nominal_part.positions_m, nominal_part.quats_wxyz, clearance_m, CONTACT_FRICTION)
    # When the cell's clock reaches each point (the path's timing capped at the insertion speed; the physics
    # runs it through the same smoothstep): the speed a ledge is met at.
    t = path_times_s(nominal_part.poses(), nominal_part.t_s, DEFAULT_SPEED_LIMIT_M_PER_S)  # (n,)
    return Fit(depth_m=-nominal_part.positions_m[:, 2], engaged_m=float(-T_pa[2, 3]),
               radial_clearance_m=0.5 * clearance_m, success_tolerance_m=tol,
               axis_world=-R_world_part[:, 2], seat_gap_m=seat_gap_m(task),
               region=region, lateral_axes_world=R_world_part[:, :2].T.copy(), ledges=ledges_in, time_s=t)


def fit_region(geoms: list[dict], T_part_assembled: np.ndarray, clearance_m: float, success_tolerance_m: float
               ) -> LateralRegion | None:
    """The fit's measured lateral free region at the hold (:mod:`agile_core.free_region`), None when it is round.

    A round fit (a bore, or one of 8 or more facets) keeps the disk of half the task's clearance.
    """
    region = lateral_region(geoms, T_part_assembled, clearance_m, success_tolerance_m)
    if region.round_radius_m() is not None or not np.isfinite(region.support_m).any():
        return None  # round, or geometry the probe finds no room in (then the disk of the clearance, as before)
    return region


def seat_gap_m(task) -> float:
    """The task's seat gap (m), checked: >= 0, inf allowed (nothing stops the object)."""
    if not hasattr(type(task), "seat_gap_m") and not hasattr(task, "seat_gap_m"):
        raise PluginError(f"task '{task.name}' ({type(task).__name__}) has no seat_gap_m, which the physical Δx "
                          f"model needs: add it to the Task (0.0 if the object rests on the part when assembled, "
                          f"math.inf if nothing stops it; docs/plugins.md)")
    gap = float(boundary.call_plugin(f"task '{task.name}' seat_gap_m", lambda: task.seat_gap_m))
    if not gap >= 0:
        raise AgileError(f"task '{task.name}': seat_gap_m {gap!r} must be >= 0 m (0: the object rests on the part "
                         f"when assembled; inf: nothing stops it)")
    return gap


def _pose_summary(T: np.ndarray) -> TargetPose:
    """The report's target_pose: {"pos_m": [x, y, z], "yaw_deg"}, as in ``agile reach --json``."""
    return TargetPose(pos_m=[float(v) for v in T[:3, 3]], yaw_deg=yaw_deg(T))


def _choose(scores: Sequence[Score]) -> str | None:
    feasible = [(s.score, s.name) for s in scores if s.feasible and s.score is not None and np.isfinite(s.score)]
    return min(feasible, key=lambda t: t[0])[1] if feasible else None


NEAR_TIE_ODDS = 1.5  # chosen : other P(best) of 60 : 40 or closer is a near-tie


def near_ties(scores: Sequence[Score], chosen: str | None) -> list[str]:
    """The other feasible robots the evaluator cannot tell apart from ``chosen``, best first.

    A robot is a near-tie when the chosen robot is at most :data:`NEAR_TIE_ODDS` times as likely to give
    the best outcome (``P(best)``; between the two, 60 : 40 or closer): the choice between them is close to a
    coin flip, and the report says so instead of presenting it as a confident pick. Empty without probabilities.
    """
    by_name = {s.name: s for s in scores}
    best = by_name.get(chosen) if chosen is not None else None
    if best is None or best.probability is None or not best.probability > 0:
        return []
    close = [s for s in scores if s.name != chosen and s.feasible and s.probability is not None
             and s.probability * NEAR_TIE_ODDS >= best.probability]
    return [s.name for s in sorted(close, key=lambda s: -(s.probability or 0.0))]


def chosen_text(chosen: str | None, near_tie: Sequence[str] = ()) -> str:
    """'panda', 'panda ≈ ur5e' (a near-tie), or 'nobody': the short form summaries print."""
    return (chosen or "nobody") + "".join(f" ≈ {n}" for n in near_tie)


class Cell:
    """The robots of a cell, with their kinematic models built once."""

    def __init__(
        self,
        robots: str | Sequence[str] | None = None,
        robots_dir: Iterable[Path] = (),
        registry: Registry | None = None,
        localization_mm: float = DEFAULT_LOCALIZATION_MM,
    ):
        if not (np.isfinite(localization_mm) and localization_mm >= 0):
            raise UsageError(f"--localization-mm {localization_mm}: must be a finite error >= 0 mm")
        self.registry = registry or default_registry()
        self.localization_mm = float(localization_mm)  # the cell's part-localization error (1 sigma): one source
        loaded = load_robots(list(robots_dir), self.registry.model_names())
        if robots is not None and not isinstance(robots, str):
            robots = ",".join(robots)
        self.robots = select_robots(loaded, robots)
        self._models: dict[str, Any] = {}
        self._evaluators: dict[tuple, Any] = {}
        self._paths: BoundedCache = BoundedCache(PATH_CACHE_SIZE)  # solved IK paths (reach_nominal's cache)

    def model(self, robot: LoadedRobot):
        if robot.spec.name not in self._models:
            self._models[robot.spec.name] = self.registry.robot_model(robot.spec)
        return self._models[robot.spec.name]

    def evaluator(self, name: str, options: dict | None = None):
        key = (name, repr(sorted((options or {}).items())))
        if key not in self._evaluators:
            self._evaluators[key] = self.registry.evaluator(name, **(options or {}))
        return self._evaluators[key]

    def context(self, task, localization_mm: float, outcome_samples: dict | None = None,
                realization: str = DEFAULT_MODEL) -> EvaluationContext:
        """What evaluators may know about the task and the cell (``realization``: the Δx model in use)."""
        clearance = float(boundary.call_plugin(f"task '{task.name}' clearance_m", lambda: task.clearance_m))
        localization_m = localization_mm * 1e-3
        reference = (reference_dx_m(realization, clearance, localization_m, seat_gap_m(task))
                     if np.isfinite(clearance) and clearance > 0 else None)
        return EvaluationContext(task=task.name, clearance_m=clearance, localization_m=localization_m,
                                 outcome_samples=outcome_samples, make_evaluator=self.registry.evaluator,
                                 reference_dx_m=reference)

    def run(
        self,
        task_name: str,
        *,
        evaluator: str = "aif",
        evaluator_options: dict | None = None,
        target_pose=None,
        realization: str = DEFAULT_MODEL,
        nominal: NominalPath | None = None,
        policy: Path | None = None,
        localization_mm: float | None = None,
    ) -> TaskRun:
        """Allocate one task. ``nominal`` (or the rollout of ``policy``) replaces the shipped nominal path.

        ``localization_mm`` overrides the cell's part-localization error for this run (None: the cell's).
        """
        if localization_mm is None:
            localization_mm = self.localization_mm
        if ALIASES.get(realization, realization) == "paper":
            localization_mm = 0.0  # the paper's Δx counts the robot's repeatability only (eqs. 4-6)
        realization = ALIASES.get(realization, realization)
        if realization not in REALIZATIONS:
            raise UnknownNameError.of("realization model", realization, REALIZATIONS)
        t0 = time.perf_counter()
        task = self.registry.task(task_name)
        ev = self.evaluator(evaluator, evaluator_options)
        T_world_part = target_pose_matrix(target_pose)
        nominal_part = nominal if nominal is not None else nominal_for(task, policy, self.registry)
        models = [self.model(r) for r in self.robots]
        solved = reach_nominal(nominal_part, task.T_object_grasp, self.robots, T_world_part, self.registry,
                               models=models, spin_free=bool(task.spins_tool), path_cache=self._paths)
        nominal_world, paths = solved.nominal_world, solved.paths
        if not (np.isfinite(localization_mm) and localization_mm >= 0):
            raise UsageError(f"--localization-mm {localization_mm}: must be a finite error >= 0 mm")
        clearance_m = float(boundary.call_plugin(f"task '{task.name}' clearance_m", lambda: task.clearance_m))
        try:
            real = realize_details([r.spec for r in self.robots], paths, models, model=realization,
                                   localization_m=localization_mm * 1e-3, clearance_m=clearance_m,
                                   fit=task_fit(task, nominal_part, clearance_m, T_world_part))
        except ValueError as exc:
            raise AgileError(f"task '{task.name}', Δx model '{realization}': {exc}") from None
        candidates = [
            Candidate(spec=r.spec, path=p, dx_m=np.asarray(d.dx_m, dtype=float), feasible=p.feasible,
                      reasons=list(p.reasons) + ([d.sources["note"]] if "note" in d.sources else []),
                      offset_m=d.offset_m, fail_share=d.fail_share)
            for r, p, d in zip(self.robots, paths, real)
        ]
        samples = outcome_samples([r.spec.name for r in self.robots], real, realization)
        context = self.context(task, localization_mm, samples, realization)
        scores = boundary.evaluate(ev, nominal_world, candidates, context)
        chosen = _choose(scores)
        robots = []
        for r, p, c, s in zip(self.robots, paths, candidates, scores):
            robots.append(
                RobotReport(
                    name=r.spec.name,
                    model=r.spec.model,
                    feasible=s.feasible,
                    score=s.score,
                    probability=s.probability,
                    dx_mm=s.dx_mm if s.dx_mm is not None else float(np.max(c.dx_m) * 1e3),
                    max_residual_mm=float(np.max(p.pos_residual_m) * 1e3),
                    min_manipulability=float(np.min(p.manipulability)),
                    reasons=list(dict.fromkeys([*c.reasons, *s.reasons])),
                    breakdown=s.breakdown,
                    source=str(r.source),
                )
            )
        report = AllocationReport(
            task=task.name,
            evaluator=evaluator,
            chosen=chosen,
            near_tie=near_ties(scores, chosen),
            robots=robots,
            target_pose=_pose_summary(T_world_part),
            realization=realization,
            localization_mm=localization_mm,
            policy_sha256=nominal_part.policy_sha256,
            path_points=len(nominal_world),
            elapsed_ms=(time.perf_counter() - t0) * 1e3,
        )
        return TaskRun(task, T_world_part, nominal_world, list(self.robots), models, paths, candidates, scores, ev, report,
                       context)

    def assign(self, runs: Sequence[TaskRun], capacity: int = 1) -> AssignmentReport:
        """Assign the tasks of ``runs`` to this cell's robots on their score matrix."""
        names = [r.spec.name for r in self.robots]
        S = np.full((len(runs), len(names)), np.nan)  # (n_tasks, n_robots)
        for i, run in enumerate(runs):
            for rep in run.report.robots:
                if rep.feasible and rep.score is not None:
                    S[i, names.index(rep.name)] = rep.score
        plan = assign(S, capacity)
        why = unassigned_reasons(S, names, plan, capacity)
        entries = []
        individual_total = 0.0
        for i, run in enumerate(runs):
            j = plan.robot_of_task[i]
            best = run.report.chosen
            best_score = S[i, names.index(best)] if best else None
            individual_total += 0.0 if best_score is None else float(best_score)
            entries.append(
                AssignmentEntry(
                    task=run.report.task,
                    robot=None if j is None else names[j],
                    score=None if j is None else float(S[i, j]),
                    individual_best=best,
                    individual_best_score=None if best_score is None else float(best_score),
                    unassigned_reason=why[i],
                )
            )
        return AssignmentReport(
            capacity=capacity,
            total_score=plan.total_score,
            individual_total_score=individual_total,
            plan=entries,
            allocations=[r.report for r in runs],
        )


@dataclass(frozen=True)
class TaskItem:
    """One task's allocation as a unit of work for ``agile_core.executor`` (picklable; the worker rebuilds the cell)."""

    task: str
    robots: tuple[str, ...]
    robots_dir: tuple[str, ...]  # the folders of the robots' YAML files
    options: dict  # Cell.run keyword arguments


_WORKER_CELLS: dict[tuple, Cell] = {}  # per process: (robots, robots_dir) -> Cell


def run_task_item(item: TaskItem) -> dict:
    """Cell.run in a worker; returns the picklable part of the TaskRun (see :meth:`Cell.run_many`)."""
    key = (item.robots, item.robots_dir)
    if key not in _WORKER_CELLS:
        _WORKER_CELLS[key] = Cell(list(item.robots), [Path(d) for d in item.robots_dir])
    run = _WORKER_CELLS[key].run(item.task, **item.options)
    return {k: getattr(run, k) for k in ("T_world_part", "nominal_world", "paths", "candidates", "scores", "report")}


def run_many(cell: Cell, task_names: Sequence[str], executor=None, **options) -> list[TaskRun]:
    """``cell.run`` for every task, through ``executor`` (default: in this process, on ``cell`` itself).

    Other executors' workers rebuild the cell from the same robot files with the default registry; the
    driver puts each TaskRun back together with its own task, models and evaluator, so recordings and
    plots work as after ``cell.run``. The reports are identical apart from ``elapsed_ms``.
    """
    if executor is None or executor.name == "local":
        return [cell.run(t, **options) for t in task_names]
    dirs = tuple(dict.fromkeys(str(Path(r.source).parent) for r in cell.robots))
    items = [TaskItem(t, tuple(r.spec.name for r in cell.robots), dirs, dict(options)) for t in task_names]
    runs = []
    for name, outcome in zip(task_names, executor.map(run_task_item, items)):
        if not outcome.ok:
            raise AgileError(f"task '{name}': {outcome.error}")
        part = outcome.value
        task = cell.registry.task(name)
        runs.append(TaskRun(task=task, robots=list(cell.robots), models=[cell.model(r) for r in cell.robots],
                            evaluator=cell.evaluator(options.get("evaluator", "aif"), options.get("evaluator_options")),
                            context=cell.context(task, part["report"].localization_mm,
                                                 realization=part["report"].realization), **part))
    return runs


def allocate(
    tasks: str | Sequence[str],
    *,
    robots: str | Sequence[str] | None = None,
    robots_dir: Iterable[Path] = (),
    evaluator: str = "aif",
    evaluator_options: dict | None = None,
    target_pose=None,
    realization: str = DEFAULT_MODEL,
    policy: Path | None = None,
    localization_mm: float = DEFAULT_LOCALIZATION_MM,
    assign_capacity: int | None = None,
) -> AllocationReport | list[AllocationReport] | AssignmentReport:
    """Allocate one task (-> AllocationReport) or several (-> list), or assign several
    tasks jointly when ``assign_capacity`` is given (-> AssignmentReport)."""
    cell = Cell(robots, robots_dir, localization_mm=localization_mm)
    names = [tasks] if isinstance(tasks, str) else list(tasks)
    if not names:
        raise UsageError("no task given; see `agile tasks list`")
    runs = [
        cell.run(n, evaluator=evaluator, evaluator_options=evaluator_options, target_pose=target_pose,
                 realization=realization, policy=policy)
        for n in names
    ]
    if assign_capacity is not None:
        return cell.assign(runs, assign_capacity)
    reports = [r.report for r in runs]
    return reports[0] if isinstance(tasks, str) else reports

"""Does the evaluator's ranking predict the physics? (the ``agile validate`` engine)

For every robot: the evaluator's score (lower is better) and probability, the
physics figures from :func:`agile_physics.simulate.simulate_robot`, the ranking
by each, Kendall's τ-b between them (``scipy.stats.kendalltau``), whether the
evaluator's chosen robot is the physics' best, and how often each robot gave
the best outcome (``win_rate``) next to the evaluator's ``probability``.

**The physics ranking** (:data:`RANKING`, chosen before any sweep): success
rate first (higher is better), ties broken by the median over runs of the
contact force while the object is held at the assembled pose (lower is
better; the quasi-static Hooke's-law force ``k · Δx``). Two robots tie when
their success rates are equal and their hold forces are within
:data:`TIE_N`. Peak (impact-dominated) and time-mean forces are reported
beside it, with their own τ.

**win_rate**: run ``i`` of every robot has the same part-localization error
(common random numbers), so run ``i`` is one trial of "which robot does this
part best": the winner is the robot that succeeded with the lowest hold force
(robots within :data:`TIE_N` of it share the win equally); a run in which no
robot succeeded has no winner and is left out. ``win_rate`` of a robot is its
share of the wins, so the win rates of the feasible robots sum to 1 (when any
run has a winner). ``tv_distance`` = ½ Σ |probability − win_rate|.

**How sure the runs are of τ** (``kendall_tau_interval``): the physics ranking rests on a few runs per
robot, so τ-b is also given with a percentile bootstrap over the runs (:func:`tau_interval`): run indices
are resampled with replacement, the same indices for every robot (common random numbers), the success
rates, medians and ranks recomputed, τ-b taken against the same scores (from 5 runs on; fewer give none).
A wide interval says the runs, not the evaluator, limit what the comparison can show (docs/physics.md §6:
over 30 robots the 8-run τ moved by up to 0.53 across seeds 0, 1 and 2).

**Whether the physics separates the choice from its best** (``separation``): where the evaluator's choice is
not the physics' best, the two are compared run by run on the same parts (common random numbers): in each run
the better of the two is the one that succeeded, or, both having succeeded, the one with the lower hold force
(within :data:`TIE_N`: neither). A two-sided sign test (``scipy.stats.binomtest``) over the runs one of them
won says whether the physics' own runs tell them apart; where they do not (p > :data:`SEPARATION_P`) the
verdict stays ``disagrees`` and its note says that the physics does not separate them at these runs.

A validation in which no robot touched the part in any run, or in which the
physics does not rank the robots apart (every robot tied), has nothing to
predict: it is *inconclusive* and never counts as agreement. When several
robots tie for the physics' best, the evaluator agrees if it chose one of them.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.stats import binomtest, kendalltau

from agile_core.cell import near_ties
from agile_physics.simulate import PhysicsOptions, RobotSimulation, simulate_robot

RANK_METRIC = "hold_contact_force_n"
RANKING = "success_rate (higher better), then median hold_contact_force_n (lower better)"
TIE_N = 1e-3  # physics figures closer than this (N) do not rank robots apart
TAU_BOOTSTRAP = 1000  # resamples of the runs for kendall_tau_interval
TAU_LEVEL = 0.95
MIN_BOOTSTRAP_RUNS = 5  # fewer runs have too few distinct resamples (2 runs: 3) for an interval to mean anything
BOOTSTRAP_SEED = 20261217
ALSO_REPORTED = ("peak_contact_force_n", "mean_contact_force_n", "rms_deviation_mm", RANK_METRIC)
SEPARATION_P = 0.05  # a sign test above this: the runs do not tell the two robots apart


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


def physics_order_key(row: dict) -> tuple[float, float] | None:
    """Sort key of :data:`RANKING` (smaller is better), or None without physics figures."""
    s, h = row.get("success_rate"), row.get(RANK_METRIC)
    if s is None or h is None or not np.isfinite(h):
        return None
    return (-float(s), float(h))


def physics_ranks(rows: list[dict]) -> list[float | None]:
    """Dense physics rank per row (1 = best; robots tied by :data:`RANKING` share a rank); None without figures."""
    keys = [physics_order_key(r) if r.get("feasible", True) else None for r in rows]
    idx = sorted((i for i, k in enumerate(keys) if k is not None), key=lambda i: keys[i])
    out: list[float | None] = [None] * len(rows)
    rank, prev = 0, None
    for i in idx:
        k = keys[i]
        if prev is None or k[0] != prev[0] or k[1] > prev[1] + TIE_N:
            rank += 1
            prev = k
        out[i] = float(rank)
    return out


def _run_outcome(r) -> float:
    """A run's outcome to compare robots by (lower is better): its hold force if it succeeded, else inf."""
    ok = r.status == "ok" and r.success and np.isfinite(r.hold_contact_force_n)
    return float(r.hold_contact_force_n) if ok else np.inf


def win_rates(sims: list[RobotSimulation], feasible: list[bool]) -> tuple[list[float | None], int]:
    """Share of runs in which each robot gave the best outcome (module docstring), and the number of decided runs."""
    n_runs = max((len(s.runs) for s, f in zip(sims, feasible) if f), default=0)
    wins = np.zeros(len(sims))
    decided = 0
    for i in range(n_runs):
        hold = np.full(len(sims), np.inf)
        for j, (s, f) in enumerate(zip(sims, feasible)):
            if f and i < len(s.runs):
                hold[j] = _run_outcome(s.runs[i])
        if not np.isfinite(hold).any():
            continue
        best = hold <= hold.min() + TIE_N
        wins[best] += 1.0 / best.sum()
        decided += 1
    if decided == 0:
        return [None] * len(sims), 0
    return [float(w / decided) if f else None for w, f in zip(wins, feasible)], decided


def paired_record(a: RobotSimulation, b: RobotSimulation) -> tuple[int, int]:
    """Runs in which ``a`` did better than ``b`` and runs in which ``b`` did better than ``a``, run i against run i
    (the same part): success first, then the lower hold force (closer than :data:`TIE_N`: neither)."""
    wins_a = wins_b = 0
    for ra, rb in zip(a.runs, b.runs):
        fa, fb = _run_outcome(ra), _run_outcome(rb)
        if (np.isinf(fa) and np.isinf(fb)) or abs(fa - fb) <= TIE_N:  # neither succeeded, or the same hold
            continue
        wins_a += fa < fb
        wins_b += fb < fa
    return wins_a, wins_b


def tau_interval(scores: list, sims: list[RobotSimulation], n_boot: int = TAU_BOOTSTRAP,
                 level: float = TAU_LEVEL, bootstrap_seed: int = BOOTSTRAP_SEED) -> list[float] | None:
    """Percentile bootstrap interval ``[lo, hi]`` of τ-b over the runs (module docstring); None without two
    scored robots with at least :data:`MIN_BOOTSTRAP_RUNS` runs. ``scores`` (R,) the evaluator's score per
    simulation, None where not compared. Deterministic (fixed seed)."""
    use = [i for i, (g, s) in enumerate(zip(scores, sims))
           if g is not None and np.isfinite(g) and s.ok_runs()]
    n_runs = max((len(sims[i].runs) for i in use), default=0)
    if len(use) < 2 or n_runs < MIN_BOOTSTRAP_RUNS:
        return None
    # (R, n) per stable run its success and hold force; NaN where the run is unstable (or the force unknown),
    # so the NaN-aware mean and median below are RobotSimulation.summary()'s figures over the stable runs.
    success = np.full((len(use), n_runs), np.nan)
    hold = np.full((len(use), n_runs), np.nan)
    for a, i in enumerate(use):
        for j, r in enumerate(sims[i].runs):
            if r.status == "ok":
                success[a, j] = float(r.success)
                hold[a, j] = r.hold_contact_force_n if np.isfinite(r.hold_contact_force_n) else np.nan
    g = [float(scores[i]) for i in use]
    idx = np.random.default_rng(bootstrap_seed).integers(0, n_runs, size=(n_boot, n_runs))  # (B, n), shared by all robots
    taus = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a resample with no stable run of a robot: NaN, unranked
        for b in idx:
            rate, med = np.nanmean(success[:, b], axis=1), np.nanmedian(hold[:, b], axis=1)
            rows = [{"success_rate": None if not np.isfinite(r) else float(r), RANK_METRIC: float(m)}
                    for r, m in zip(rate, med)]
            t = _tau(g, physics_ranks(rows))
            if t is not None:
                taus.append(t)
    if not taus:
        return None
    lo, hi = np.percentile(taus, [50 * (1 - level), 50 * (1 + level)])
    return [float(lo), float(hi)]


def tv_distance(p: list, q: list) -> float | None:
    """½ Σ |p − q| over the entries where both are known (None if any feasible entry is missing)."""
    pairs = [(a, b) for a, b in zip(p, q) if a is not None or b is not None]
    if not pairs or any(a is None or b is None for a, b in pairs):
        return None
    return float(0.5 * sum(abs(a - b) for a, b in pairs))


@dataclass
class Validation:
    task: str
    evaluator: str
    rows: list[dict] = field(default_factory=list)
    chosen: str | None = None
    physics_best: str | None = None
    physics_best_tied: list = field(default_factory=list)  # every robot tied with the best by RANKING
    near_tie: list = field(default_factory=list)  # robots the evaluator declared a near-tie with its choice
    # where the choice is not the physics' best: {"robots": [chosen, best], "wins": [a, b], "p_value": p}
    separation: dict | None = None
    kendall_tau: float | None = None
    kendall_tau_interval: list | None = None  # [lo, hi] 95 % bootstrap over the runs (tau_interval)
    kendall_tau_by: dict = field(default_factory=dict)
    decided_runs: int = 0
    tv_distance: float | None = None
    agrees: bool = False
    verdict: str = "inconclusive"  # "agrees" | "disagrees" | "inconclusive"
    note: str = ""
    options: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "task": self.task,
            "evaluator": self.evaluator,
            "ranking": RANKING,
            "chosen": self.chosen,
            "physics_best": self.physics_best,
            "physics_best_tied": self.physics_best_tied,
            "near_tie": self.near_tie,
            "separation": self.separation,
            "kendall_tau": self.kendall_tau,
            "kendall_tau_interval": self.kendall_tau_interval,
            "kendall_tau_by": self.kendall_tau_by,
            "decided_runs": self.decided_runs,
            "tv_distance": self.tv_distance,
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
                                 *ALSO_REPORTED)},
        })
    feas = [r for r in rows if r["feasible"]]
    wr, decided = win_rates(sims, [r["feasible"] for r in rows])
    # Probabilities of the feasible robots renormalized over them (an evaluator may have scored others too).
    probs = [r["probability"] for r in rows]
    for r, w in zip(rows, wr):
        r["win_rate"] = w
    score_vals = [r["score"] for r in rows]
    phys = physics_ranks(rows)
    for r, a, b in zip(rows, _ranks(score_vals), phys):
        r["rank_evaluator"], r["rank_physics"] = a, (None if b is None else int(b))
    v = Validation(task=task, evaluator=evaluator, rows=rows, options=options or {}, decided_runs=decided)
    v.tv_distance = tv_distance(probs, wr) if decided else None
    scored = [r for r in feas if r["score"] is not None and np.isfinite(r["score"])]
    v.chosen = min(scored, key=lambda r: r["score"])["robot"] if scored else None
    v.near_tie = near_ties([sc for sc, r in zip(scores, rows) if r["feasible"]], v.chosen)
    measured = [r for r, p in zip(rows, phys) if p is not None]
    if measured:
        v.physics_best_tied = [r["robot"] for r, p in zip(rows, phys) if p == 1.0]
        v.physics_best = v.physics_best_tied[0]
    v.kendall_tau = _tau(score_vals, phys)
    v.kendall_tau_interval = tau_interval(score_vals, sims) if v.kendall_tau is not None else None
    v.kendall_tau_by = {m: _tau(score_vals, [r[m] if r["feasible"] else None for r in rows]) for m in ALSO_REPORTED}
    touched = sum((r["touched_runs"] or 0) for r in feas)
    if not feas:
        v.note = "no robot can reach the path: nothing to validate"
    elif touched == 0:
        v.note = "no robot touched the part in any run: the forces are all zero and predict nothing"
    elif len(measured) < 2:
        v.note = "fewer than two robots have physics figures: no ranking to compare"
    elif len(v.physics_best_tied) == len(measured):
        v.note = (f"every robot ties by {RANKING} (hold forces within {TIE_N:g} N): "
                  "the physics does not rank them, so there is nothing to agree with")
    else:
        v.agrees = v.chosen in v.physics_best_tied
        if v.agrees:
            v.physics_best = v.chosen
        v.verdict = "agrees" if v.agrees else "disagrees"
        declared = [n for n in v.physics_best_tied if n in v.near_tie]
        notes = []
        if not v.agrees and declared:
            # Still a disagreement, but not a confident wrong pick: the report told the user it could not choose.
            notes.append(f"the physics' best {', '.join(declared)} is a near-tie the evaluator declared with {v.chosen}")
        if not v.agrees and v.chosen is not None and v.physics_best is not None:
            by_name = {s.robot: s for s in sims}
            a, b = paired_record(by_name[v.chosen], by_name[v.physics_best])
            p = float(binomtest(b, a + b, 0.5).pvalue) if a + b else 1.0
            v.separation = {"robots": [v.chosen, v.physics_best], "wins": [a, b], "p_value": p}
            if p > SEPARATION_P:
                n_runs = min(len(by_name[v.chosen].runs), len(by_name[v.physics_best].runs))
                notes.append(f"the physics does not separate {v.physics_best} from {v.chosen} at these {n_runs} runs: "
                             f"{v.physics_best} did better on {b} parts, {v.chosen} on {a} (sign test p {p:.2f}); "
                             f"more runs (--runs) can")
        v.note = "; ".join(notes)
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


def simulate_cell(run, *, runs: int = 5, seed: int = 0, options: PhysicsOptions = PhysicsOptions(), nominal=None,
                  progress=None, simulate=simulate_robot) -> list[RobotSimulation]:
    """Simulate every robot of an allocation ``run`` (a ``Cell.run`` result) with the same seeds."""
    nominal_part = nominal if nominal is not None else run.task.nominal_path()
    sims = []
    for robot, model, path in zip(run.robots, run.models, run.paths):
        if progress:
            progress(robot.spec.name)
        sims.append(simulate(run.task, robot.spec, model, run.T_world_part, runs=runs, seed=seed,
                             options=options, robot_path=path, nominal=nominal_part))
    return sims


def validate(
    cell,
    task_name: str,
    *,
    evaluator: str = "aif",
    evaluator_options: dict | None = None,
    realization: str | None = None,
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

    The allocation uses the cell's own part-localization error (``cell.localization_mm``), the same one the
    physics draws from unless ``options`` says otherwise.
    """
    from agile_core.executor import LocalExecutor

    kw = {} if realization is None else {"realization": realization}
    run = cell.run(task_name, evaluator=evaluator, evaluator_options=evaluator_options, target_pose=target_pose,
                   nominal=nominal, **kw)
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
    opts = {"runs": runs, "seed": seed, "realization": run.report.realization,
            **{k: getattr(options, k) for k in options.__dataclass_fields__}}
    return compare(run.task.name, evaluator, run.scores, sims, opts)

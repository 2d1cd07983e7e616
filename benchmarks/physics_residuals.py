"""Per run, the deviation model's hold force for that run's own errors against the physics' (docs/physics.md §6).

``physics_validation.py`` compares medians; this compares runs. Every physics run records the part's
localization error and the robot's offset it drew (common random numbers), so the ``physical`` model can be
evaluated on exactly those errors (``agile_core.deviation.hold_force_n``): the error ``e`` across the fit's
axis plus the friction's lag where the path left the joints (the stick-slip's) on the wall, ``k · max(0, |e| −
c_r)`` or the distance to a tilted tool's lens, and
in quadrature the seat's push ``max(F_ax, k (z − g))`` of a part that sits ``z`` closer along the axis than
measured (``F_ax`` the model's stall force at that command, ``g`` the seat gap), a predicted jam or a catch on
a ledge on the way in (for that run's lateral error) marked. Per robot it prints the measured and predicted
success rates and median hold forces, the ratio of the mean measured to the mean predicted force and the
per-run Pearson r (both over the runs both assemble); per arm family the median ratio (a family the model
under-predicts everywhere shows a ratio above the others); per task, run by run, how many failed runs the model
predicts to fail and how many successful ones it calls failed, and Kendall's τ-b of the per-run-median prediction
against the physics ranking (success first, then median hold force) next to the τ-b of G that
``physics_validation.py`` reports.

The runs come from ``physics_validation.py``'s cache (``--cache``): run that first with the same ``--runs``
and ``--seed``; a robot without cached runs is simulated here (and cached).

    .venv/bin/python benchmarks/physics_residuals.py [--tasks peg_in_hole] [--runs 8] [--seed 0] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.stats import kendalltau

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "plugins"))

from physics_validation import VARIANTS, CachedSimulator  # noqa: E402

from agile_core.cell import Cell, task_fit  # noqa: E402
from agile_core.deviation import hold_force_n, realize_details  # noqa: E402
from agile_physics.simulate import PhysicsOptions  # noqa: E402
from agile_physics.validate import RANK_METRIC, physics_ranks, simulate_cell  # noqa: E402


def predicted_hold_n(real, run, axis_world: np.ndarray, R_world_part: np.ndarray) -> float:
    """The physical model's hold force (N) for one physics run's own errors (inf: predicted jam)."""
    # The command is planned for the measured part; the true part sits at +d in the measured frame.
    e = -R_world_part @ (np.asarray(run.localization_mm) * 1e-3) + np.asarray(run.robot_offset_mm) * 1e-3
    along = float(e @ axis_world)  # > 0: the part sits closer than measured
    approach = R_world_part[:, :2].T @ e  # (2,) the fit's frame: part x, y
    lateral = approach + real.sources["trail_xy_mm"][-1] * 1e-3
    return float(hold_force_n(real, lateral[None], np.array([along]), approach[None])[0])


def family(model: str) -> str:
    return model.split(":")[-1]


def task_residuals(task_name: str, args, sim: CachedSimulator) -> dict:
    cell = Cell(robots_dir=[args.robots_dir])
    run = cell.run(task_name)
    nominal = run.task.nominal_path()
    fit = task_fit(run.task, nominal, run.task.clearance_m, run.T_world_part)
    if fit is None or fit.axis_world is None:
        raise SystemExit(f"task '{task_name}': its nominal path is not in the part frame; no fit to compare in")
    real = realize_details([r.spec for r in run.robots], run.paths, run.models, "physical",
                           localization_m=cell.localization_mm * 1e-3, clearance_m=run.task.clearance_m, fit=fit)
    sims = simulate_cell(run, runs=args.runs, seed=args.seed, options=PhysicsOptions(), nominal=nominal, simulate=sim)
    axis = np.asarray(fit.axis_world, dtype=float)
    rows = []
    runs = {"failed_predicted": 0, "failed_missed": 0, "succeeded_called_failed": 0, "succeeded": 0}
    for robot, path, r, s, score in zip(run.robots, run.paths, real, sims, run.scores):
        ok = s.ok_runs()
        if not ok or path is None:
            continue
        pred = np.array([predicted_hold_n(r, x, axis, run.T_world_part[:3, :3]) for x in ok])
        meas = np.array([x.hold_contact_force_n for x in ok])
        finite = np.isfinite(pred)  # the run's part assembled in the model
        success = np.array([x.success for x in ok])
        both = finite & success
        runs["failed_predicted"] += int(np.sum(~success & ~finite))
        runs["failed_missed"] += int(np.sum(~success & finite))
        runs["succeeded_called_failed"] += int(np.sum(success & ~finite))
        runs["succeeded"] += int(np.sum(success))
        corr = (float(np.corrcoef(pred[both], meas[both])[0, 1])
                if both.sum() > 2 and np.std(pred[both]) > 0 and np.std(meas[both]) > 0 else None)
        rows.append({"robot": robot.spec.name, "family": family(robot.spec.model),
                     "stiffness_n_per_m": robot.spec.stiffness_n_per_m, "G": score.score,
                     "success_rate": float(np.mean([x.success for x in ok])),
                     "predicted_success": float(finite.mean()),
                     "hold_n": float(np.median(meas)),
                     "predicted_hold_n": float(np.median(pred[finite])) if finite.any() else None,
                     "ratio": float(meas[both].mean() / pred[both].mean()) if both.any() and pred[both].mean() > 0
                     else None,
                     "per_run_r": corr})
    phys = physics_ranks([{"success_rate": x["success_rate"], RANK_METRIC: x["hold_n"]} for x in rows])
    # Ranked as the physics is: predicted success rate first, then the median predicted hold force.
    pred_rank = physics_ranks([{"success_rate": x["predicted_success"],
                                RANK_METRIC: x["predicted_hold_n"] if x["predicted_hold_n"] is not None else 0.0}
                               for x in rows])
    fam = {}
    for x in rows:
        if x["ratio"] is not None:
            fam.setdefault(x["family"], []).append(x["ratio"])
    return {"task": task_name, "rows": rows, "policy_sha256": nominal.policy_sha256[:12],
            "tau_predicted_hold": float(kendalltau(pred_rank, phys).statistic),
            "tau_G": float(kendalltau([x["G"] for x in rows], phys).statistic),
            "family_ratio": {k: float(np.median(v)) for k, v in sorted(fam.items())}, "runs": runs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="peg_in_hole,screwing,connector_insertion")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--robots-dir", type=Path, default=VARIANTS)
    ap.add_argument("--cache", type=Path, default=ROOT / "out" / "physics_cache")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    sim = CachedSimulator(args.cache)
    out = []
    for task_name in args.tasks.split(","):
        d = task_residuals(task_name, args, sim)
        out.append(d)
        print(f"\n#### {task_name} — policy {d['policy_sha256']}, {args.runs} runs, seed {args.seed}\n")
        print("| robot | k N/m | success | predicted success | hold N | predicted N | ratio | per-run r |")
        print("|---|---|---|---|---|---|---|---|")
        for x in d["rows"]:
            pred = "jam" if x["predicted_hold_n"] is None else f"{x['predicted_hold_n']:.3f}"
            ratio = "-" if x["ratio"] is None else f"{x['ratio']:.2f}"
            r = "-" if x["per_run_r"] is None else f"{x['per_run_r']:+.2f}"
            print(f"| {x['robot']} | {x['stiffness_n_per_m']:g} | {x['success_rate']:.2f} | "
                  f"{x['predicted_success']:.2f} | {x['hold_n']:.3f} | "
                  f"{pred} | {ratio} | {r} |")
        fams = ", ".join(f"{k} {v:.2f}" for k, v in d["family_ratio"].items())
        print(f"\nmeasured/predicted by family (median over its robots): {fams}; τ-b of the per-run-median prediction "
              f"{d['tau_predicted_hold']:+.2f} (of G {d['tau_G']:+.2f})")
        n = d["runs"]
        print(f"run by run: of {n['failed_predicted'] + n['failed_missed']} failed runs the model predicts "
              f"{n['failed_predicted']}; of {n['succeeded']} successful runs it calls {n['succeeded_called_failed']} failed")
    print(f"\n{sim.misses} robots simulated, {sim.hits} from the cache", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

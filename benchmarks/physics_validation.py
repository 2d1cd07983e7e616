"""Regenerate the validation tables of docs/physics.md: evaluator ranking and probability vs physics, per task.

For every shipped task, the robots of ``robots/`` (the paper's three) plus the
variants in docs/physics_variants/ (``--robots-dir``), simulated on the task's
shipped trained nominal path (``task.nominal_path()``; a task whose path does
not load stops the script with the task's own error). Each robot's runs are
cached on disk (``--cache DIR``, default ``out/physics_cache``), keyed by the
task, the robot's YAML, the nominal path's sha256, the physics options, runs
and seed, so an interrupted sweep resumes where it stopped and re-scoring with
another evaluator or deviation model costs no simulation.

Per task two comparisons are printed: the paper's three robots, and all
robots. Each has the evaluator's G, rank and probability, the physics'
success rate, median hold force, rank (success first, then hold force) and
win_rate, Kendall τ-b, and the total-variation distance between probability
and win_rate. ``--realization`` picks the deviation model (default: the
cell's default, ``physical``; ``paper`` = eqs. 4-6 only). ``--controls`` adds
the two controls (localization off; robosuite's joint friction off).

Run: .venv/bin/python benchmarks/physics_validation.py [--runs 8] [--tasks a,b] [--json out.json]
         [--realization physical|paper|configuration] [--simulate-only] [--controls]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "plugins"))

from agile_core.cell import Cell, chosen_text  # noqa: E402
from agile_physics.run import RunResult  # noqa: E402
from agile_physics.simulate import PhysicsOptions, RobotSimulation, simulate_robot  # noqa: E402
from agile_physics.validate import RANK_METRIC, compare, simulate_cell  # noqa: E402

VARIANTS = ROOT / "docs" / "physics_variants"
PAPER = ["panda", "ur5e", "iiwa"]


class CachedSimulator:
    """``simulate_robot`` with every robot's runs stored as JSON under ``root`` (resumable sweeps)."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.hits = self.misses = 0

    def key(self, task, spec, nominal, options, runs, seed) -> str:
        robot = spec.model_dump(mode="json", include={"name", "model", "stiffness_n_per_m", "repeatability_mm", "base",
                                                       "tool"})  # what the physics uses (other fields may come)
        blob = json.dumps({"task": task.name, "robot": robot, "nominal": nominal.policy_sha256,
                           "nominal_pos": hashlib.sha256(nominal.positions_m.tobytes()).hexdigest()[:16],
                           "options": asdict(options), "runs": runs, "seed": seed}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:24]

    def __call__(self, task, spec, model, T_world_part, *, runs, seed, options, robot_path, nominal):
        f = self.root / f"{task.name}-{spec.name}-{self.key(task, spec, nominal, options, runs, seed)}.json"
        if f.is_file():
            d = json.loads(f.read_text())
            self.hits += 1
            return RobotSimulation(d["task"], d["robot"], d["stiffness_n_per_m"], d["repeatability_mm"],
                                   d["feasible"], d["reasons"], [RunResult(**r) for r in d["runs"]])
        self.misses += 1
        sim = simulate_robot(task, spec, model, T_world_part, runs=runs, seed=seed, options=options,
                             robot_path=robot_path, nominal=nominal)
        d = {"task": sim.task, "robot": sim.robot, "stiffness_n_per_m": sim.stiffness_n_per_m,
             "repeatability_mm": sim.repeatability_mm, "feasible": sim.feasible, "reasons": sim.reasons,
             "runs": [r.as_dict() for r in sim.runs]}
        tmp = f.with_suffix(".tmp")
        tmp.write_text(json.dumps(d))
        tmp.replace(f)
        return sim


def _f(x, s=".3g") -> str:
    return "-" if x is None else format(x, s)


def print_table(d: dict) -> None:
    print(f"\n#### {d['task']} — {d['label']}, localization σ {d['localization_mm']} mm, joint friction "
          f"{d['joint_friction']}, deviation model {d['realization']}, policy {d['policy_sha256']}, "
          f"{d['options']['runs']} runs\n")
    print("| robot | k N/m | ±mm | G | rank | probability | success | hold N | rank | win_rate | peak N | touched |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in d["robots"]:
        print(f"| {r['robot']} | {r['stiffness_n_per_m']:g} | {r['repeatability_mm']:g} | {_f(r['score'], '.5g')} | "
              f"{_f(r['rank_evaluator'], 'd')} | {_f(r['probability'], '.3f')} | {_f(r['success_rate'], '.2f')} | "
              f"{_f(r[RANK_METRIC])} | {_f(r['rank_physics'], 'd')} | {_f(r['win_rate'], '.3f')} | "
              f"{_f(r['peak_contact_force_n'])} | {r['touched_runs']}/{r['runs']} |")
    tau = "-" if d["kendall_tau"] is None else f"{d['kendall_tau']:+.2f}"
    if d.get("kendall_tau_interval"):
        tau += " (95 % over the runs {:+.2f} to {:+.2f})".format(*d["kendall_tau_interval"])
    chosen = chosen_text("**" + str(d["chosen"]) + "**", d.get("near_tie", []))
    print(f"\nchosen {chosen}, physics best **{', '.join(d['physics_best_tied']) or '-'}**, Kendall τ-b "
          f"{tau}, TV(probability, win_rate) {_f(d['tv_distance'], '.3f')} over {d['decided_runs']} decided runs; "
          f"verdict **{d['verdict']}** {d['note']}")
    sys.stdout.flush()


def print_summary(out: list[dict]) -> None:
    print("\n| task | robots | localization σ | joint friction | model | chosen (EFE) | physics best | τ-b [95 % over runs] | "
          "TV(p, win_rate) | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for d in out:
        tau = "–" if d["kendall_tau"] is None else f"{d['kendall_tau']:+.2f}"
        if d.get("kendall_tau_interval"):
            tau += " [{:+.2f}, {:+.2f}]".format(*d["kendall_tau_interval"])
        print(f"| {d['task']} | {len(d['robots'])} | {d['localization_mm']:.1f} mm | {d['joint_friction']} | "
              f"{d['realization']} | {chosen_text(d['chosen'], d.get('near_tie', []))} | "
              f"{', '.join(d['physics_best_tied'])} | {tau} | "
              f"{_f(d['tv_distance'], '.3f')} | {d['verdict']} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", default="peg_in_hole,screwing,connector_insertion")
    ap.add_argument("--evaluator", default="aif")
    ap.add_argument("--realization", default=None, help="deviation model (default: the cell's default)")
    ap.add_argument("--robots-dir", type=Path, default=VARIANTS)
    ap.add_argument("--cache", type=Path, default=ROOT / "out" / "physics_cache")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--controls", action="store_true", help="also: localization off, joint friction off")
    ap.add_argument("--simulate-only", action="store_true", help="fill the cache, print nothing but progress")
    ap.add_argument("--summary-from", type=Path, default=None, help="print the summary of a saved --json and exit")
    args = ap.parse_args()
    if args.summary_from:
        print_summary(json.loads(args.summary_from.read_text()))
        return
    sim = CachedSimulator(args.cache)
    settings = [(0.3, "robosuite")] + ([(0.0, "robosuite"), (0.3, "none")] if args.controls else [])
    out = []
    t_start = time.perf_counter()
    for task_name in args.tasks.split(","):
        cell = Cell(robots_dir=[args.robots_dir])
        names = [r.spec.name for r in cell.robots]
        task = cell.registry.task(task_name)
        shipped = task.nominal_path()  # raises with the task's reason if the shipped path is missing/stale
        for loc, fric in settings:
            options = PhysicsOptions(localization_mm=loc, joint_friction=fric)
            kw = {} if args.realization is None else {"realization": args.realization}
            for label, robots in (("paper robots", PAPER), (f"all {len(names)} robots", names)):
                sub = Cell(robots=robots, robots_dir=[args.robots_dir], localization_mm=loc)
                sub._models = cell._models  # kinematic models are per robot name: build once
                run = sub.run(task_name, evaluator=args.evaluator, **kw)
                t0 = time.perf_counter()
                sims = simulate_cell(run, runs=args.runs, seed=args.seed, options=options, nominal=shipped,
                                     simulate=sim,
                                     progress=lambda n, t=task_name, lo=loc, fr=fric: print(
                                         f"  {t} {n} loc {lo} fric {fr}", file=sys.stderr, flush=True))
                if args.simulate_only:
                    continue
                opts = {"runs": args.runs, "seed": args.seed, **asdict(options)}
                d = compare(task_name, args.evaluator, run.scores, sims, opts).as_dict()
                d.update(label=label, policy_sha256=shipped.policy_sha256[:12], localization_mm=loc,
                         joint_friction=fric, realization=run.report.realization,
                         elapsed_s=time.perf_counter() - t0)
                out.append(d)
                print_table(d)
    print(f"\n{sim.misses} robots simulated, {sim.hits} from the cache, {time.perf_counter() - t_start:.0f} s",
          file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=str))
    if out:
        print_summary(out)


if __name__ == "__main__":
    main()

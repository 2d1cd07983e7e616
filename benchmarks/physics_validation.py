"""Regenerate the validation tables of docs/physics.md: evaluator ranking vs physics, per task.

For every shipped task: the paper's three robots (robots/*.yaml) and the same
three plus the six variants in docs/physics_variants/ (9 robots), each under
the default error model and, as a control, with the part localization error
switched off, and with robosuite's joint friction switched off. Every task
uses its shipped trained nominal path (``task.nominal_path()``, the
``tasks/<task>/nominal.npz`` checked against the policy's sha256); a task whose
path does not load stops the script with the task's own error rather than
silently falling back to anything else.

``--scripted`` is a control only: it replaces the shipped path by a hand-written
one (side approach, then straight down onto the assembled pose for peg and
screw; down beside the lip and across under it for the connector), printed as
"scripted nominal", to see how much the tables depend on the learned path.

Run: .venv/bin/python benchmarks/physics_validation.py [--runs 8] [--tasks a,b] [--json out.json] [--scripted]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.stats import kendalltau

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "plugins"))

from agile_core.cell import Cell  # noqa: E402
from agile_core.interfaces import NominalPath  # noqa: E402
from agile_physics.simulate import PhysicsOptions  # noqa: E402
from agile_physics.validate import RANK_METRIC, validate  # noqa: E402

VARIANTS = ROOT / "docs" / "physics_variants"
PAPER = ["panda", "ur5e", "iiwa"]


def scripted_nominal(task) -> NominalPath:
    """A hand-written path start -> assembled in the part frame (the ``--scripted`` control only)."""
    end = task.assembled_pos_m
    start = np.array([-0.02, 0.01, 0.03])  # approach from the side, as a cell program would: not a degenerate line
    if task.kind == "connector_insertion":
        play = task.spec.geometry.release_play_mm * 1e-3
        pts = [start, np.array([-play, 0, 0.005]), np.array([-play, 0, end[2]]), end]
        counts = [25, 30, 12]
    else:
        pts = [start, np.array([0, 0, 0.005]), end]
        counts = [25, 30]
    seg = [np.linspace(a, b, c, endpoint=False) for a, b, c in zip(pts[:-1], pts[1:], counts)]
    pos = np.vstack([*seg, end[None]])
    n = len(pos)
    return NominalPath(task.name, "scripted", np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", default="peg_in_hole,screwing,connector_insertion")
    ap.add_argument("--evaluator", default="aif")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--scripted", action="store_true",
                    help="control: use a hand-written nominal path instead of the shipped trained one")
    ap.add_argument("--summary-from", type=Path, default=None,
                    help="print the summary table of a saved --json file and exit (no simulation)")
    args = ap.parse_args()
    if args.summary_from:
        print_summary(json.loads(args.summary_from.read_text()))
        return
    out = []
    for task_name in args.tasks.split(","):
        for robots, label in ((",".join(PAPER), "paper robots"), (None, "paper robots + 6 variants")):
            cell = Cell(robots=robots, robots_dir=[VARIANTS] if robots is None else [])
            task = cell.registry.task(task_name)
            if args.scripted:
                nominal, source, policy = scripted_nominal(task), "scripted", "-"
            else:
                shipped = task.nominal_path()  # raises with the task's reason if the shipped path is missing/stale
                nominal, source, policy = None, "trained", shipped.policy_sha256[:12]
            for loc, fric in ((0.3, "robosuite"), (0.0, "robosuite"), (0.3, "none")):
                t0 = time.perf_counter()
                v = validate(cell, task_name, evaluator=args.evaluator, runs=args.runs, seed=args.seed,
                             options=PhysicsOptions(localization_mm=loc, joint_friction=fric), nominal=nominal)
                d = v.as_dict()
                d.update(label=label, nominal=source, policy_sha256=policy, localization_mm=loc, joint_friction=fric,
                         elapsed_s=time.perf_counter() - t0)
                out.append(d)
                print(f"\n### {task_name} — {label}, localization σ {loc} mm, joint friction {fric}, "
                      f"{source} nominal (policy {policy}), {args.runs} runs ({d['elapsed_s']:.0f} s)\n")
                print(f"| robot | k N/m | ±mm | G ({args.evaluator}) | rank | hold N | rank | peak N | mean N | "
                      "success | touched |")
                print("|---|---|---|---|---|---|---|---|---|---|---|")
                for r in d["robots"]:
                    f = lambda x, s=".3g": "-" if x is None else format(x, s)  # noqa: E731
                    print(f"| {r['robot']} | {r['stiffness_n_per_m']:g} | {r['repeatability_mm']:g} | "
                          f"{f(r['score'], '.5g')} | {f(r['rank_evaluator'], 'd')} | {f(r[RANK_METRIC])} | "
                          f"{f(r['rank_physics'], 'd')} | {f(r['peak_contact_force_n'])} | "
                          f"{f(r['mean_contact_force_n'])} | {f(r['success_rate'], '.2f')} | "
                          f"{r['touched_runs']}/{r['runs']} |")
                tau = "-" if d["kendall_tau"] is None else f"{d['kendall_tau']:+.2f}"
                by = ", ".join(f"{k}: {'-' if t is None else format(t, '+.2f')}" for k, t in d["kendall_tau_by"].items())
                print(f"\nchosen **{d['chosen']}**, physics best **{d['physics_best']}**, Kendall τ {tau} "
                      f"(by {by}); verdict **{d['verdict']}** {d['note']}")
                sys.stdout.flush()
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=str))
    print_summary(out)


def _tau_or_none(x: list, y: list) -> float | None:
    """Kendall τ-b over the pairs where both are known; None when either side is constant."""
    pairs = [(a, b) for a, b in zip(x, y) if a is not None and b is not None]
    if len(pairs) < 2 or len({a for a, _ in pairs}) < 2 or len({b for _, b in pairs}) < 2:
        return None
    return float(kendalltau(*zip(*pairs)).statistic)


def _tau_localized(d: dict) -> float | None:
    """τ(G_loc, hold): the same robots re-scored with the run's localization error in Δx (``--localization-mm``).

    Only the evaluator is re-run; the physics figures are the saved ones.
    """
    rows = [r for r in d["robots"] if r["feasible"]]
    cell = Cell(robots=[r["robot"] for r in rows], robots_dir=[VARIANTS])
    run = cell.run(d["task"], evaluator=d["evaluator"], localization_mm=d["localization_mm"])
    G = {r.name: r.score for r in run.report.robots}
    return _tau_or_none([G[r["robot"]] for r in rows], [r[RANK_METRIC] for r in rows])


def print_summary(out: list[dict]) -> None:
    """One line per validation; τ(k, hold) and τ(k·r, hold) rank the same rows by stiffness alone and by Δx ∝ k·r;
    τ(G_loc, hold) re-scores them with the part-localization error counted in Δx."""
    print("\n| task | robots | localization σ | joint friction | chosen (EFE) | physics best | τ(G, hold) | "
          "τ(G_loc, hold) | τ(k, hold) | τ(k·r, hold) | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for d in out:
        rows = [r for r in d["robots"] if r["feasible"]]
        hold = [r[RANK_METRIC] for r in rows]
        taus = (d["kendall_tau"], _tau_localized(d), _tau_or_none([r["stiffness_n_per_m"] for r in rows], hold),
                _tau_or_none([r["stiffness_n_per_m"] * r["repeatability_mm"] for r in rows], hold))
        t = ["–" if v is None else f"{v:+.2f}" for v in taus]
        best = ", ".join(d["physics_best_tied"]) if d["verdict"] != "disagrees" else d["physics_best"]
        print(f"| {d['task']} | {len(d['robots'])} | {d['localization_mm']:.1f} mm | {d['joint_friction']} | "
              f"{d['chosen']} | {best} | {t[0]} | {t[1]} | {t[2]} | {t[3]} | {d['verdict']} |")


if __name__ == "__main__":
    main()

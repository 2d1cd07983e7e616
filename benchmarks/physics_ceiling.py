"""How far can any evaluator agree with an 8-run physics ranking? The physics against itself.

The validation targets of docs/physics.md §6 compare G with a physics ranking
(success rate, then median hold force) measured on 8 seeded runs per robot.
Those 8 runs are a sample: a second set of 8 runs ranks the robots differently.
This script pools the independent runs the cache of
``benchmarks/physics_validation.py`` holds per robot — seed 0 at 24 runs (its
first 8 are seed 0's 8-run set) and seeds 1 and 2 at 8 runs, 40 runs, five
disjoint blocks of 8, the same part errors for every robot within a block —
and prints per task:

- **physics vs physics**: Kendall τ-b between the rankings of two disjoint
  8-run blocks (10 pairs): how well the physics reproduces itself at 8 runs;
- **ceiling**: τ-b between the ranking of the other 32 runs and each held-out
  8-run block (5 blocks): what a predictor that knew the physics from 32 runs
  would score against 8 — an upper bound no evaluator is expected to beat;
- **physics half vs half**: τ-b between the first 20 and the last 20 runs;
- **G**: the evaluator's τ-b against each block, and against all 40 runs
  (with the 95 % bootstrap over the runs, ``validate.tau_interval``);
- on the paper's three robots, TV(probability, win_rate) over the 40 runs.

Only reads the cache unless a robot is missing (then it simulates and stores it).

Run: .venv/bin/python benchmarks/physics_ceiling.py [--tasks a,b] [--json out.json]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "plugins"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from physics_validation import PAPER, VARIANTS, CachedSimulator  # noqa: E402

from agile_core.cell import Cell  # noqa: E402
from agile_physics.simulate import PhysicsOptions  # noqa: E402
from agile_physics.validate import _tau, compare, physics_ranks, simulate_cell  # noqa: E402

SETS = ((24, 0), (8, 1), (8, 2))  # (runs, seed) held in the cache; disjoint draws
BLOCK = 8


def pooled(run, sim, shipped, options):
    """Per robot its 40 runs (seed 0's 24, then seeds 1 and 2), and the blocks' run ranges."""
    parts = [simulate_cell(run, runs=n, seed=s, options=options, nominal=shipped, simulate=sim) for n, s in SETS]
    sims = [replace(p[0], runs=[r for q in p for r in q.runs]) for p in zip(*parts)]
    total = sum(n for n, _ in SETS)
    return sims, [(a, a + BLOCK) for a in range(0, total, BLOCK)]


def block(sims, lo, hi):
    return [replace(s, runs=s.runs[lo:hi]) for s in sims]


def others(sims, lo, hi):
    return [replace(s, runs=s.runs[:lo] + s.runs[hi:]) for s in sims]


def ranks(sims, feasible):
    """The physics ranking (success, then median hold) of one set of runs; None where not compared."""
    return physics_ranks([{**s.summary(), "feasible": f} for s, f in zip(sims, feasible)])


def summarize(xs):
    xs = [x for x in xs if x is not None]
    return {"mean": float(np.mean(xs)), "min": float(np.min(xs)), "max": float(np.max(xs)), "values": xs}


def measure(task_name, cell, sim, label, robots):
    sub = Cell(robots=robots, robots_dir=[VARIANTS])
    sub._models = cell._models
    run = sub.run(task_name)
    shipped = cell.registry.task(task_name).nominal_path()
    sims, blocks = pooled(run, sim, shipped, PhysicsOptions())
    ok = [sc.feasible and s.feasible for sc, s in zip(run.scores, sims)]
    g = [sc.score if f else None for sc, f in zip(run.scores, ok)]
    pp = [_tau(ranks(block(sims, *a), ok), ranks(block(sims, *b), ok)) for a, b in itertools.combinations(blocks, 2)]
    ceiling = [_tau(ranks(others(sims, *b), ok), ranks(block(sims, *b), ok)) for b in blocks]
    half = len(sims[0].runs) // 2
    split = _tau(ranks(block(sims, 0, half), ok), ranks(block(sims, half, 2 * half), ok))
    g_blocks = [_tau(g, ranks(block(sims, *b), ok)) for b in blocks]
    full = compare(task_name, "aif", run.scores, sims)
    return {"task": task_name, "label": label, "robots": len(robots), "runs": len(sims[0].runs),
            "physics_vs_physics_8": summarize(pp), "ceiling_32_vs_8": summarize(ceiling),
            "g_vs_8": summarize(g_blocks), "physics_half_vs_half": split, "g_vs_all": full.kendall_tau,
            "g_vs_all_interval": full.kendall_tau_interval, "tv_all": full.tv_distance,
            "chosen": full.chosen, "physics_best": full.physics_best_tied}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", default="peg_in_hole,screwing,connector_insertion")
    ap.add_argument("--cache", type=Path, default=ROOT / "out" / "physics_cache")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    sim = CachedSimulator(args.cache)
    cell = Cell(robots_dir=[VARIANTS])
    names = [r.spec.name for r in cell.robots]
    out = []
    for task_name in args.tasks.split(","):
        for label, robots in (("paper robots", PAPER), (f"all {len(names)} robots", names)):
            out.append(measure(task_name, cell, sim, label, robots))
            d = out[-1]
            f = "{mean:+.2f} ({min:+.2f} … {max:+.2f})".format
            iv = d["g_vs_all_interval"] or [float("nan")] * 2
            half = d["runs"] // 2
            print(f"{task_name:20s} {label:14s} physics vs physics (8 : 8) {f(**d['physics_vs_physics_8'])}  "
                  f"ceiling (32 : 8) {f(**d['ceiling_32_vs_8'])}  G vs 8 {f(**d['g_vs_8'])}  "
                  f"physics {half} : {half} {d['physics_half_vs_half']:+.2f}  G vs {d['runs']} {d['g_vs_all']:+.2f} [{iv[0]:+.2f}, {iv[1]:+.2f}]  "
                  f"TV {d['tv_all']:.3f}  chosen {d['chosen']}  best {', '.join(d['physics_best'])}", flush=True)
    print(f"{sim.misses} robots simulated, {sim.hits} from the cache", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

"""Speed-up of --executor process / ray over local, for `agile validate` and `agile learn --all`, in one run.

Each command runs end to end as a user would type it (a fresh `agile` process: imports, a
local Ray's start-up and the workers' imports are all counted), once per executor, one
after the other in the same run. The answers must be identical (validate: the whole JSON; learn: every policy's weights),
else the script exits 1. The load average before and after is printed beside the ratios,
because on a shared machine the other processes take cores from the pool.

    .venv/bin/python benchmarks/bench_scaling.py                  # validate --runs 8 and learn --all
    .venv/bin/python benchmarks/bench_scaling.py --skip-learn --runs 4
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PROJECT = Path(__file__).resolve().parents[1]
AGILE = [sys.executable, "-c", "from agile_core.cli.main import main; main()"]


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load {one:.2f} (1 min) {five:.2f} (5 min) on {os.cpu_count()} cores"


def run(args: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    res = subprocess.run([*AGILE, *args], capture_output=True, text=True, cwd=PROJECT)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        sys.exit(f"agile {' '.join(args)} failed ({res.returncode}): {res.stderr.strip()[-400:]}")
    return wall, res.stdout


def report(name: str, times: dict[str, float]) -> None:
    base = times["local"]
    for kind, t in times.items():
        ratio = "" if kind == "local" else f"  speed-up {base / t:.2f}x vs local"
        print(f"  {name:<8} {kind:<8} {t:7.1f} s{ratio}")


def bench_validate(executors: list[str], task: str, runs: int, robots_dirs: list[str]) -> dict[str, float]:
    args = ["validate", task, "--runs", str(runs), "--json"] + [a for d in robots_dirs for a in ("--robots-dir", d)]
    times, outs = {}, {}
    for kind in executors:
        times[kind], outs[kind] = run(args + ["--executor", kind])
    robots = len(json.loads(outs["local"])["robots"])
    print(f"validate {task} --runs {runs}: {robots} robots, {robots * runs} simulation runs")
    report("validate", times)
    same = all(json.loads(outs[k]) == json.loads(outs["local"]) for k in executors)
    print(f"  figures identical under {', '.join(executors)}: {same}")
    if not same:
        sys.exit(1)
    return times


def bench_learn(executors: list[str], frames: int) -> dict[str, float]:
    import torch

    times = {}
    with tempfile.TemporaryDirectory(prefix="bench-scaling-") as tmp:
        for kind in executors:
            times[kind], out = run(["learn", "--all", "--frames", str(frames), "--eval-every", "0", "--json",
                                    "--out", f"{tmp}/{kind}", "--executor", kind])
        tasks = [s["task"] for s in json.loads(out)]
        print(f"learn --all --frames {frames}: {len(tasks)} tasks ({', '.join(tasks)})")
        report("learn", times)
        same = True
        for task in tasks:
            ref = torch.load(f"{tmp}/local/{task}/policy.pt", weights_only=True)["state_dict"]
            for kind in executors:
                sd = torch.load(f"{tmp}/{kind}/{task}/policy.pt", weights_only=True)["state_dict"]
                same &= all(torch.equal(ref[k], sd[k]) for k in ref)
        print(f"  policies identical under {', '.join(executors)}: {same}")
        if not same:
            sys.exit(1)
    return times


def validate_costs(task: str, runs: int, robots_dirs: list[str]) -> None:
    """In-process: the driver's share and the cost of one simulation run; the projection to C cores."""
    from agile_core.cell import Cell
    from agile_core.executor import LocalExecutor
    from agile_physics.validate import validate

    class Recording(LocalExecutor):
        def map(self, fn, items, *, retries=1):
            self.outcomes = super().map(fn, items, retries=retries)
            return self.outcomes

    ex = Recording()
    t0 = time.perf_counter()
    validate(Cell(robots_dir=[Path(d) for d in robots_dirs]), task, runs=runs, executor=ex)
    total = time.perf_counter() - t0
    sims = [o.value for o in ex.outcomes if o.value.runs]
    n_runs = sum(len(s.runs) for s in sims)
    sim_s = sum(o.wall_s for o in ex.outcomes)
    per_run = sim_s / max(1, n_runs)
    driver = total - sim_s
    print(f"per-item costs (in-process, after imports): driver {driver:.1f} s (allocation, ranking), "
          f"{n_runs} runs x {per_run:.2f} s (scene build included)")
    print("  projected validate time on C cores, ceil(runs / C) rounds of one run: "
          + ", ".join(f"C={c}: {driver + -(-n_runs // c) * per_run:.0f} s" for c in sorted({1, 2, 8, 32, n_runs}) if c <= n_runs)
          + " (+ start-up: imports ~3 s, a local Ray ~6 s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="peg_in_hole")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--robots-dir", action="append", default=None, help="default: docs/physics_variants")
    ap.add_argument("--executors", default="local,process,ray")
    ap.add_argument("--learn-frames", type=int, default=32768)
    ap.add_argument("--skip-learn", action="store_true")
    ap.add_argument("--skip-validate", action="store_true")
    a = ap.parse_args()
    executors = a.executors.split(",")
    if executors[0] != "local":
        sys.exit("--executors: the first must be local (the reference)")
    if "ray" in executors:
        try:
            import ray  # noqa: F401
        except ImportError:
            executors.remove("ray")
            print("ray not installed (pip install -e '.[ray]'): skipping --executor ray")
    print(f"before: {load()}")
    if not a.skip_validate:
        bench_validate(executors, a.task, a.runs, a.robots_dir or ["docs/physics_variants"])
        validate_costs(a.task, a.runs, a.robots_dir or ["docs/physics_variants"])
    if not a.skip_learn:
        bench_learn(executors, a.learn_frames)
    print(f"after:  {load()}")


if __name__ == "__main__":
    main()

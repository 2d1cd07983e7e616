"""PPO learner throughput: env steps/s including training, for a fixed frame count on one task.

Runs :func:`agile_learning.ppo.train` as ``bench_ppo.py``'s ``run_ours`` does
(the task's ``ppo`` settings, deterministic evaluation on 200 held-out goals
every 32,768 frames, no nominal path) for ``--frames`` frames, ``--repeats``
times in this process, and prints per run: wall time, env steps/s over the
whole call (compiling the MuJoCo batch models, evaluations and checkpoints
included) and over the batches after the first (steady state: the first
batch carries the one-time model compiles of the process). The last line is
JSON with the medians and the load average before and after.

To compare two versions of the code, run this script with ``PYTHONPATH``
pointing at each in turn, interleaved, in the same session.

Usage: PYTHONPATH=.:plugins .venv/bin/python benchmarks/bench_ppo_throughput.py [--task peg_in_hole]
       [--frames 262144] [--repeats 3] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import torch

from agile_learning.ppo import train
from agile_tasks.task import AssemblyTask

PROJECT = Path(__file__).resolve().parents[1]
EVAL_EPISODES = 200
EVAL_EVERY_FRAMES = 32768


def run(task, frames: int, seed: int) -> dict:
    cfg = task.spec.ppo.model_copy(update={"frames": frames})
    eval_every = max(1, EVAL_EVERY_FRAMES // cfg.frames_per_batch)
    marks = []

    def on_batch(row):
        marks.append((time.perf_counter(), row["frames"]))

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        res = train(task, cfg, Path(d), seed=seed, eval_every=eval_every, eval_episodes=EVAL_EPISODES,
                    on_batch=on_batch, write_nominal=False)
        wall = time.perf_counter() - t0
    (t1, f1), (t2, f2) = marks[0], marks[-1]
    return {"wall_s": round(wall, 2), "fps": round(res.frames / wall), "fps_after_first_batch": round((f2 - f1) / (t2 - t1)),
            "first_batch_s": round(t1 - t0, 2), "frames": res.frames}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="peg_in_hole")
    ap.add_argument("--frames", type=int, default=262_144)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    task = AssemblyTask(PROJECT / "tasks" / args.task)
    load_before = os.getloadavg()[0]
    runs = []
    for _ in range(args.repeats):
        r = run(task, args.frames, args.seed)
        runs.append(r)
        print(json.dumps(r), flush=True)
    med = {k: statistics.median(r[k] for r in runs) for k in ("wall_s", "fps", "fps_after_first_batch", "first_batch_s")}
    print(json.dumps({"bench": "ppo_throughput", "task": args.task, "frames": args.frames, "repeats": args.repeats,
                      "unit": "env steps/s incl. training", "better": "higher", **med,
                      "load": [round(load_before, 2), round(os.getloadavg()[0], 2)],
                      "code": str(Path(__import__("agile_learning").__file__).parent)}))


if __name__ == "__main__":
    main()

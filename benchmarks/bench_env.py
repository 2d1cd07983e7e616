"""Throughput of the kinematic env: batched MuJoCo collision checks vs one check per pose.

Ours: :class:`agile_core.collision.BatchCollider` (256 copies of the
scene in one MjModel, one ``mj_kinematics`` + ``mj_collision`` per batch).
Peer: the straightforward loop, one single-scene MjData per pose (set qpos,
``mj_kinematics``, ``mj_collision``, read the contacts). Both check the same
poses (a scripted disassembly's states, in and out of the fit) and must give
the same distances. Also reported: ``KinematicBatch.step`` and the TorchRL
``Collector`` and the lean rollout ``agile learn`` uses (env + stochastic
actor) in env steps per second.

Usage: .venv/bin/python benchmarks/bench_env.py [--task peg_in_hole] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np
import torch

from agile_core.collision import BatchCollider
from agile_learning.env import AssemblyEnv
from agile_learning.kinematic import KinematicBatch
from agile_learning.ppo import build_modules
from agile_core.task_scene import scene_xml
from agile_tasks.task import AssemblyTask
from timing import timed

PROJECT = Path(__file__).resolve().parents[1]
N = 256


def scripted_states(task, n: int, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses (k, 3), quats (k, 4) visited by a scripted exit-then-approach controller, plus its actions."""
    w = KinematicBatch(task, n, seed=0)
    b = w.deadband
    pos, quat, acts = [], [], []
    rng = np.random.default_rng(0)
    for _ in range(steps):
        u = np.zeros((n, w.action_dim))
        inside = w.pos_m[:, 2] < 1e-3
        u[:, 2] = np.where(inside, 1.0, 0.0)
        off = np.clip((w.goal_m - w.pos_m) / w.max_step_m, -1, 1)
        u[~inside, :3] = np.sign(off[~inside]) * (b + np.abs(off[~inside]) * (1 - b))
        u[:, :2] += rng.normal(0, 0.1, (n, 2))  # some lateral error: blocked moves happen too
        acts.append(u)
        new_pos, new_psi, _ = w.propose(u)
        pos.append(new_pos)
        quat.append(w.quats_wxyz(new_psi))
        out = w.step(u)
        w.reset(out["terminated"] | out["truncated"])
    return np.concatenate(pos), np.concatenate(quat), np.stack(acts)


def per_pose_loop(task, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    model = mujoco.MjModel.from_xml_string(scene_xml(task.name, task.geoms()))
    data = mujoco.MjData(model)
    out = np.zeros(len(pos))
    for i in range(len(pos)):
        data.qpos[:3] = pos[i]
        data.qpos[3:7] = quat[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        if data.ncon:
            out[i] = min(0.0, float(data.contact.dist[: data.ncon].min()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="peg_in_hole")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(1)
    task = AssemblyTask(PROJECT / "tasks" / args.task)
    pos, quat, acts = scripted_states(task, N, 40)
    k = len(pos)
    collider = BatchCollider(task.geoms(), N, task.name)

    t_ours, d_ours = timed(lambda: collider.min_distance_m(pos, quat), args.repeats)
    t_peer, d_peer = timed(lambda: per_pose_loop(task, pos, quat), args.repeats)
    # The copies sit up to a few metres from the origin: the convex solver agrees to ~0.1 um.
    np.testing.assert_allclose(np.minimum(d_ours, 0.0), d_peer, atol=1e-7)
    inside = float(np.mean(pos[:, 2] < 0))

    world = KinematicBatch(task, N, seed=1)

    def env_steps():
        for a in acts:
            out = world.step(a)
            world.reset(out["terminated"] | out["truncated"])

    t_env, _ = timed(env_steps, args.repeats)

    from torchrl.collectors import Collector

    def collector_fps(n_envs: int) -> float:
        env = AssemblyEnv(task, n_envs, seed=0)
        _, actor, _ = build_modules(env.core.obs_dim, env.core.action_dim, task.spec.ppo)
        fpb = 16 * n_envs
        collector = Collector(env, actor, frames_per_batch=fpb, total_frames=fpb * (args.repeats + 1),
                              auto_register_policy_transforms=False)
        it = iter(collector)
        next(it)  # warm-up batch
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            next(it)
            times.append(time.perf_counter() - t0)
        collector.shutdown()
        return fpb / statistics.median(times)

    fps = {n: collector_fps(n) for n in (N, 4 * N)}

    def lean_fps(n_envs: int) -> float:
        """What ``agile learn`` collects with: the actor's net over KinematicBatch into one TensorDict."""
        from agile_learning.collect import LeanCollector

        col = LeanCollector(task, n_envs, 32, seed=0)
        net, _, _ = build_modules(col.obs_dim, col.act_dim, task.spec.ppo)
        t, _ = timed(lambda: col.collect(net), args.repeats)
        return 32 * n_envs / t

    lean = lean_fps(N)

    ours, peer = k / t_ours, k / t_peer
    print(f"task {task.name}: {k} poses ({inside:.0%} inside the part)")
    print(f"batched collision check : {ours:12,.0f} poses/s")
    print(f"per-pose MuJoCo loop    : {peer:12,.0f} poses/s")
    print(f"KinematicBatch.step     : {len(acts) * N / t_env:12,.0f} env steps/s (scripted actions)")
    for n, f in fps.items():
        print(f"Collector, {n:4d} envs   : {f:12,.0f} env steps/s (env + untrained stochastic actor)")
    print(f"LeanCollector, {N} envs : {lean:12,.0f} env steps/s (env + untrained stochastic actor)")
    print(json.dumps({
        "bench": "env_collision",
        "ours": round(ours),
        "peer": round(peer),
        "unit": "poses/s",
        "ratio": round(ours / peer, 2),
        "better": "higher",
        "notes": (f"{task.name}, {N} copies per MjModel vs one mj_kinematics+mj_collision per pose; "
                  f"env step {len(acts) * N / t_env:,.0f}/s, collector {fps[N]:,.0f} frames/s ({N} envs), "
                  f"{fps[4 * N]:,.0f} ({4 * N} envs), lean rollout {lean:,.0f} ({N} envs); "
                  "2 shared cores, medians of repeats"),
    }))


if __name__ == "__main__":
    main()

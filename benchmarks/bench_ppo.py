"""PPO time to 95 %: our TorchRL PPO vs Stable-Baselines3 PPO on our three tasks, 3 seeds each.

Both learn the same kinematic env (:class:`KinematicBatch`; SB3 through a
``VecEnv`` adapter over the same batched MuJoCo checks), in the same run: two
trainings at a time (``--workers``), each in its own process on one torch
thread, ours beside ours and then SB3 beside SB3, so both sides share the two
cores alike (and the bench fits in 20 minutes). Success is measured the same way for both: a
deterministic rollout on 200 held-out goals every ``--eval-every-frames``
frames (counted in both clocks); the clock stops at the first evaluation with
success >= 0.95 and collision <= 0.05.

Peers: SB3 PPO with its own defaults (8 envs, n_steps 2048, batch 64, 10
epochs, lr 3e-4; its default network, 64x64, is also ours; seed 0 only by
default, ``--sb3-default-seeds``: it is the slowest peer by far) and SB3 PPO
with our rollout/update shape and network sizes (the task's ``ppo`` section),
3 seeds. Per task the peer is the SB3 variant with the lower
median time. A run that does not reach the target stops at its cap and counts
as the cap (for SB3 that makes the ratio a lower bound). SB3's cap is
``--cap-factor`` x our median on the task (so the bench answers "at least
that many times faster?" without running SB3 for minutes), at least
``--min-peer-cap-s``. Printed: per-task medians, ratio, frames to 95 % and
env steps/s including training; the last JSON line's ``ratio`` is the worst
task's ratio.

Usage: .venv/bin/python benchmarks/bench_ppo.py [--tasks peg_in_hole,...] [--seeds 0,1,2] [--cap-s 120]
Needs the ``bench`` extras (stable-baselines3, gymnasium).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import torch

from agile_learning.kinematic import KinematicBatch
from agile_learning.ppo import train
from agile_learning.rollout import policy_stats
from agile_tasks.task import AssemblyTask

PROJECT = Path(__file__).resolve().parents[1]
TARGET = (0.95, 0.05)
EVAL_EPISODES = 200
TASKS = ["peg_in_hole", "screwing", "connector_insertion"]


def run_ours(task, seed: int, cap_s: float, eval_every_frames: int) -> dict:
    cfg = task.spec.ppo.model_copy(update={"frames": 50_000_000})
    eval_every = max(1, eval_every_frames // cfg.frames_per_batch)
    t0 = time.perf_counter()
    state = {"hit": None, "last": None}

    def on_batch(row):
        state["last"] = row
        if state["hit"] is None and row.get("eval_success", 0) >= TARGET[0] and row.get("eval_collision", 1) <= TARGET[1]:
            state["hit"] = (time.perf_counter() - t0, row["frames"])
        if time.perf_counter() - t0 > cap_s:
            raise TimeoutError

    with tempfile.TemporaryDirectory() as d:
        try:
            train(task, cfg, Path(d), seed=seed, eval_every=eval_every, eval_episodes=EVAL_EPISODES,
                  on_batch=on_batch, write_nominal=False, stop_at=TARGET)
        except TimeoutError:
            pass
    wall = time.perf_counter() - t0
    frames = state["last"]["frames"] if state["last"] else 0
    hit = state["hit"]
    return {"time_s": hit[0] if hit else None, "frames": hit[1] if hit else frames, "fps": frames / wall}


def run_sb3(task, seed: int, cap_s: float, defaults: bool, eval_every_frames: int) -> dict:
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv

    class KinematicVecEnv(VecEnv):
        """SB3 VecEnv over KinematicBatch: the same MuJoCo-checked env, auto-reset as SB3 expects."""

        def __init__(self, n: int):
            self.world = KinematicBatch(task, n, seed, stagger=True)
            obs_space = gym.spaces.Box(-np.inf, np.inf, (self.world.obs_dim,), np.float32)
            act_space = gym.spaces.Box(-1.0, 1.0, (self.world.action_dim,), np.float32)
            super().__init__(n, obs_space, act_space)
            self._actions = None

        def reset(self):
            self.world.reset()
            return self.world.observation()

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            out = self.world.step(self._actions)
            done = out["terminated"] | out["truncated"]
            obs_terminal = self.world.observation()
            infos = [{} for _ in range(self.num_envs)]
            for i in np.flatnonzero(done):
                infos[i] = {"terminal_observation": obs_terminal[i],
                            "TimeLimit.truncated": bool(out["truncated"][i] and not out["terminated"][i])}
            if done.any():
                self.world.reset(done)
            return self.world.observation(), out["reward"].astype(np.float32), done, infos

        def close(self):
            pass

        def get_attr(self, attr_name, indices=None):
            return [None] * self.num_envs

        def set_attr(self, attr_name, value, indices=None):
            pass

        def env_method(self, method_name, *args, indices=None, **kwargs):
            return [None] * self.num_envs

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * self.num_envs

        def seed(self, seed=None):
            return [seed] * self.num_envs

    class Policy:
        def __init__(self, model):
            self.model = model

        def act(self, obs: torch.Tensor) -> torch.Tensor:
            a, _ = self.model.predict(obs.numpy(), deterministic=True)
            return torch.from_numpy(np.clip(a, -1, 1))

    p = task.spec.ppo
    if defaults:
        env = KinematicVecEnv(8)
        kw = {}
    else:
        env = KinematicVecEnv(p.n_envs)
        kw = dict(n_steps=p.frames_per_batch // p.n_envs, batch_size=p.minibatch_size, n_epochs=p.epochs,
                  learning_rate=p.lr, ent_coef=p.entropy_coeff, gamma=p.gamma, gae_lambda=p.lmbda,
                  policy_kwargs=dict(net_arch=list(p.hidden)))
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kw)
    t0 = time.perf_counter()
    state = {"hit": None, "next_eval": eval_every_frames}

    class Stop(BaseCallback):
        def _on_step(self):
            return state["hit"] is None and time.perf_counter() - t0 < cap_s

        def _on_rollout_end(self):
            if self.num_timesteps >= state["next_eval"]:
                state["next_eval"] += eval_every_frames
                ev = policy_stats(task, Policy(self.model), EVAL_EPISODES, seed=10_000 + self.num_timesteps)
                if ev["success_rate"] >= TARGET[0] and ev["collision_rate"] <= TARGET[1]:
                    state["hit"] = (time.perf_counter() - t0, self.num_timesteps)

    model.learn(total_timesteps=50_000_000, callback=Stop())
    wall = time.perf_counter() - t0
    hit = state["hit"]
    return {"time_s": hit[0] if hit else None, "frames": hit[1] if hit else model.num_timesteps,
            "fps": model.num_timesteps / wall}


def _job(kind: str, task_name: str, seed: int, cap_s: float, eval_every_frames: int) -> dict:
    """One capped training in a worker process, on one torch thread (``kind``: ours, sb3-defaults, sb3-our-shape)."""
    torch.set_num_threads(1)
    task = AssemblyTask(PROJECT / "tasks" / task_name)
    if kind == "ours":
        return run_ours(task, seed, cap_s, eval_every_frames)
    return run_sb3(task, seed, cap_s, kind == "sb3-defaults", eval_every_frames)


def _median_time(runs: list[dict], cap: float) -> float:
    return statistics.median([r["time_s"] if r["time_s"] is not None else cap for r in runs])


def _fmt(runs: list[dict]) -> str:
    return ", ".join(f"{r['time_s']:.1f} s" if r["time_s"] is not None else "miss" for r in runs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--cap-s", type=float, default=75.0, help="cap of each of our runs")
    ap.add_argument("--cap-factor", type=float, default=2.0, help="SB3's cap = this x our median on the task")
    ap.add_argument("--sb3-default-seeds", default="0",
                    help="seeds of the SB3-defaults peer (its 2,560 minibatches per 16k-frame rollout make it the "
                         "slowest; one seed keeps the bench inside 20 minutes)")
    ap.add_argument("--min-peer-cap-s", type=float, default=30.0)
    ap.add_argument("--eval-every-frames", type=int, default=32768)
    ap.add_argument("--workers", type=int, default=2,
                    help="trainings at a time, one torch thread each (2: one per core; ours run beside ours, SB3 "
                         "beside SB3, so both sides share the machine alike)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    seeds = [int(s) for s in args.seeds.split(",")]
    default_seeds = [int(s) for s in args.sb3_default_seeds.split(",") if s.strip()]
    tasks = args.tasks.split(",")
    load_before = os.getloadavg()[0]
    t_start = time.perf_counter()
    per_task = {}
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        # Ours first, every task (their medians set SB3's caps), then every SB3 run.
        ours_f = {name: [pool.submit(_job, "ours", name, s, args.cap_s, args.eval_every_frames) for s in seeds]
                  for name in tasks}
        ours = {name: [f.result() for f in fs] for name, fs in ours_f.items()}
        t_ours = {name: _median_time(ours[name], args.cap_s) for name in tasks}
        peer_cap = {name: max(args.min_peer_cap_s, args.cap_factor * t_ours[name]) for name in tasks}
        peers_f = {name: {label: [pool.submit(_job, label, name, s, peer_cap[name], args.eval_every_frames)
                                  for s in peer_seeds]
                          for label, peer_seeds in (("sb3-defaults", default_seeds), ("sb3-our-shape", seeds))
                          if peer_seeds}
                   for name in tasks}
        peers_all = {name: {k: [f.result() for f in fs] for k, fs in d.items()} for name, d in peers_f.items()}
    for name in tasks:
        peers, cap = peers_all[name], peer_cap[name]
        label = min(peers, key=lambda k: _median_time(peers[k], cap))
        t_peer = _median_time(peers[label], cap)
        peer_missed = sum(r["time_s"] is None for r in peers[label])
        n_peer = len(peers[label])
        row = {
            "ours_s": round(t_ours[name], 1), "peer_s": round(t_peer, 1), "peer": label,
            "ratio": round(t_peer / t_ours[name], 2),
            "ratio_is_lower_bound": peer_missed > n_peer // 2,
            # Our median itself is the cap: both sides only give bounds, the ratio is the cap factor.
            "ratio_is_undetermined": sum(r["time_s"] is None for r in ours[name]) > len(seeds) // 2,
            "ours_runs": _fmt(ours[name]), "peer_runs": {k: _fmt(v) for k, v in peers.items()},
            "frames_to_95_ours": int(statistics.median([r["frames"] for r in ours[name]])),
            "frames_to_95_peer": int(statistics.median([r["frames"] for r in peers[label]])),
            "fps_ours": round(statistics.median([r["fps"] for r in ours[name]])),
            "fps_peer": {k: round(statistics.median([r["fps"] for r in v])) for k, v in peers.items()},
            "ours_missed": sum(r["time_s"] is None for r in ours[name]), "peer_cap_s": round(cap, 1),
        }
        per_task[name] = row
        print(json.dumps({"task": name, **row}), flush=True)
    worst = min(per_task, key=lambda k: per_task[k]["ratio"])
    w = per_task[worst]
    notes = [f"worst task {worst}: ours {w['ours_s']} s vs {w['peer']} {w['peer_s']} s (median of seeds {args.seeds})"]
    for name, r in per_task.items():
        notes.append(f"{name}: ours {r['ours_s']} s / {r['frames_to_95_ours']:,} frames / {r['fps_ours']:,} steps/s, "
                     f"{r['peer']} {r['peer_s']} s{' (cap, lower bound)' if r['ratio_is_lower_bound'] else ''} / "
                     f"{r['frames_to_95_peer']:,} frames, ratio {r['ratio']}"
                     + (" (undetermined: our median is the cap too)" if r["ratio_is_undetermined"] else ""))
    notes.append(f"target success>={TARGET[0]} & collision<={TARGET[1]} on {EVAL_EPISODES} held-out goals "
                 f"(deterministic) every {args.eval_every_frames} frames; our cap {args.cap_s:.0f} s, "
                 f"SB3 cap {args.cap_factor} x our median")
    notes.append(f"{args.workers} trainings at a time on 2 cores, load average {load_before:.1f} at start, "
                 f"{os.getloadavg()[0]:.1f} at end; "
                 f"bench took {time.perf_counter() - t_start:.0f} s")
    print(json.dumps({"bench": "ppo", "ours": w["ours_s"], "peer": w["peer_s"], "unit": "s to 95 %",
                      "ratio": w["ratio"], "better": "lower", "notes": "; ".join(notes)}))


if __name__ == "__main__":
    main()

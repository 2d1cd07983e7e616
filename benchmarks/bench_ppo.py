"""PPO time-to-95 %: our TorchRL PPO vs Stable-Baselines3 PPO on our peg-in-hole environment.

Both learn the same kinematic env (:class:`KinematicBatch`; SB3 through a
``VecEnv`` adapter over the same batched MuJoCo checks), in the same run,
with the same wall-clock cap. Success is measured the same way for both: a
deterministic rollout on 200 held-out goals every few updates; the clock
stops at the first evaluation with success >= 0.95 and collision <= 0.05.

Peers: SB3 PPO with the same network sizes (64, 64) and, by default, the same
rollout/update shape as ours (256 envs x 64 steps, 8 epochs, minibatch 2048,
lr 1e-3); ``--sb3-defaults`` runs SB3's own defaults instead (8 envs,
n_steps 2048, batch 64, 10 epochs, lr 3e-4). If a side does not reach the
target within the cap, its time is reported as the cap (a lower bound) and
the notes say so.

Usage: .venv/bin/python benchmarks/bench_ppo.py [--cap-s 600] [--seed 0] [--sb3-defaults]
Needs the ``bench`` extras (stable-baselines3, gymnasium).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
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


def run_ours(task, seed: int, cap_s: float) -> dict:
    cfg = task.spec.ppo.model_copy(update={"frames": 50_000_000})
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
            res = train(task, cfg, Path(d), seed=seed, eval_every=5, eval_episodes=EVAL_EPISODES,
                        on_batch=on_batch, write_nominal=False, stop_at=TARGET)
            frames = res.frames
            fps = res.frames / max(res.wall_s, 1e-9)
        except TimeoutError:
            frames = state["last"]["frames"]
            fps = frames / (time.perf_counter() - t0)
    hit = state["hit"]
    return {"time_s": hit[0] if hit else None, "frames": hit[1] if hit else frames, "fps": fps}


def run_sb3(task, seed: int, cap_s: float, defaults: bool) -> dict:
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

    if defaults:
        env = KinematicVecEnv(8)
        kw = dict(policy_kwargs=dict(net_arch=[64, 64]))
    else:
        env = KinematicVecEnv(256)
        kw = dict(n_steps=64, batch_size=2048, n_epochs=8, learning_rate=1e-3, ent_coef=0.0,
                  policy_kwargs=dict(net_arch=[64, 64]))
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kw)
    t0 = time.perf_counter()
    state = {"hit": None, "rollouts": 0}

    class Stop(BaseCallback):
        def _on_step(self):
            return time.perf_counter() - t0 < cap_s

        def _on_rollout_end(self):
            state["rollouts"] += 1
            if state["rollouts"] % 5 == 0:
                ev = policy_stats(task, Policy(self.model), EVAL_EPISODES, seed=10_000 + state["rollouts"])
                if ev["success_rate"] >= TARGET[0] and ev["collision_rate"] <= TARGET[1]:
                    state["hit"] = (time.perf_counter() - t0, self.num_timesteps)
                    self.model._stop = True

        def _on_rollout_start(self):
            pass

    class StopOnHit(Stop):
        def _on_step(self):
            return super()._on_step() and state["hit"] is None

    model.learn(total_timesteps=50_000_000, callback=StopOnHit())
    wall = time.perf_counter() - t0
    hit = state["hit"]
    return {"time_s": hit[0] if hit else None, "frames": hit[1] if hit else model.num_timesteps,
            "fps": model.num_timesteps / wall}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cap-s", type=float, default=600.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sb3-defaults", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)
    task = AssemblyTask(PROJECT / "tasks" / "peg_in_hole")
    ours = run_ours(task, args.seed, args.cap_s)
    print(f"ours (TorchRL PPO): {ours}")
    peer = run_sb3(task, args.seed, args.cap_s, args.sb3_defaults)
    print(f"peer (SB3 PPO{' defaults' if args.sb3_defaults else ', same shape'}): {peer}")
    t_ours = ours["time_s"] or args.cap_s
    t_peer = peer["time_s"] or args.cap_s
    notes = [f"peg_in_hole, seed {args.seed}, cap {args.cap_s:.0f} s, target success>=0.95 & collision<=0.05 "
             f"on {EVAL_EPISODES} held-out goals (deterministic), checked every 5 updates"]
    notes.append(f"frames: ours {ours['frames']}, sb3 {peer['frames']}")
    notes.append(f"env steps/s incl. training: ours {ours['fps'] or 0:,.0f}, sb3 {peer['fps']:,.0f}")
    if ours["time_s"] is None:
        notes.append("ours did not reach the target within the cap (time = cap)")
    if peer["time_s"] is None:
        notes.append("sb3 did not reach the target within the cap (time = cap, ratio is a lower bound)")
    notes.append("2 shared cores")
    print(json.dumps({"bench": "ppo", "ours": round(t_ours, 1), "peer": round(t_peer, 1), "unit": "s to 95 %",
                      "ratio": round(t_peer / t_ours, 2), "better": "lower", "notes": "; ".join(notes)}))


if __name__ == "__main__":
    main()

"""Deterministic rollouts of a policy: evaluation statistics and the nominal assembly path."""

from __future__ import annotations

import numpy as np
import torch

from agile_core.interfaces import NominalPath
from agile_core.learning.kinematic import KinematicBatch
from agile_core.learning.policy import GaussianPolicyNet


def run_episodes(task, net: GaussianPolicyNet, n_episodes: int, seed: int = 0, goals_m: np.ndarray | None = None,
                 record: bool = False) -> dict:
    """Roll ``net`` deterministically (tanh of the mean) for ``n_episodes`` fresh goals, all in one batch.

    Returns ``success`` (n,) bool, ``collided`` (n,) bool (any blocked move),
    ``steps`` (n,) steps until the goal (or max steps), ``returns`` (n,), and
    with ``record`` the trajectories ``pos_m`` (T+1, n, 3), ``psi_rad``
    (T+1, n), ``blocked`` (T, n).
    """
    world = KinematicBatch(task, n_episodes, seed)
    if goals_m is not None:
        world.reset(goals_m=np.asarray(goals_m, dtype=float).reshape(n_episodes, 3))
    alive = np.ones(n_episodes, dtype=bool)
    success = np.zeros(n_episodes, dtype=bool)
    collided = np.zeros(n_episodes, dtype=bool)
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes)
    pos, psi, blocked_log = [world.pos_m.copy()], [world.psi_rad.copy()], []
    for _ in range(world.max_steps):
        action = net.act(torch.from_numpy(world.observation())).numpy()
        # Finished episodes stand still (zero action) so their final pose is kept.
        action[~alive] = 0.0
        out = world.step(action)
        blocked = out["blocked"] & alive
        collided |= blocked
        returns += np.where(alive, out["reward"], 0.0)
        steps += alive
        success |= out["success"] & alive
        alive &= ~out["success"]
        if record:
            pos.append(world.pos_m.copy())
            psi.append(world.psi_rad.copy())
            blocked_log.append(blocked)
        if not alive.any():
            break
    result = {"success": success, "collided": collided, "steps": steps, "returns": returns}
    if record:
        result.update(pos_m=np.stack(pos), psi_rad=np.stack(psi), blocked=np.stack(blocked_log))
    return result


def policy_stats(task, net: GaussianPolicyNet, n_episodes: int, seed: int = 0) -> dict:
    """The ``agile check-policy`` numbers for ``n_episodes`` goals from the goal cloud."""
    r = run_episodes(task, net, n_episodes, seed)
    return {
        "task": task.name,
        "episodes": int(n_episodes),
        "success_rate": float(r["success"].mean()),
        "collision_rate": float(r["collided"].mean()),
        "mean_steps": float(r["steps"].mean()),
        "mean_return": float(r["returns"].mean()),
    }


def nominal_from_rollout(task, net: GaussianPolicyNet, policy_sha256: str, goal_m=None) -> NominalPath:
    """Roll out to ``goal_m`` (default: the goal cloud's centre), reverse, and return the assembly path.

    Steps where the object did not move (blocked, or standing at the goal)
    are dropped, so consecutive points always differ; the path runs
    start -> assembled in the part frame.
    """
    if goal_m is None:
        goal_m = np.asarray(task.spec.goal_cloud.center_mm) * 1e-3
    r = run_episodes(task, net, 1, seed=0, goals_m=np.asarray(goal_m, dtype=float)[None], record=True)
    if not r["success"][0]:
        raise RuntimeError(f"task '{task.name}': the policy did not reach the goal {np.round(np.asarray(goal_m) * 1e3, 2).tolist()} mm in its rollout")
    pos = r["pos_m"][:, 0]  # (T+1, 3)
    psi = r["psi_rad"][:, 0]  # (T+1,)
    keep = np.ones(len(pos), dtype=bool)
    keep[1:] = (np.linalg.norm(np.diff(pos, axis=0), axis=1) > 0) | (np.abs(np.diff(psi)) > 0)
    pos, psi = pos[keep][::-1].copy(), psi[keep][::-1].copy()
    quats = np.zeros((len(psi), 4))
    quats[:, 0], quats[:, 3] = np.cos(psi / 2), np.sin(psi / 2)
    dt = task.spec.env.step_time_s
    return NominalPath(task=task.name, policy_sha256=policy_sha256, t_s=np.arange(len(pos)) * dt,
                       positions_m=pos, quats_wxyz=quats, frame="part")

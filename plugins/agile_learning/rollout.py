"""Deterministic rollouts of a policy: evaluation statistics and the nominal assembly path."""

from __future__ import annotations

import numpy as np
import torch

from agile_core.interfaces import NominalPath
from agile_core.collision import BatchCollider
from agile_learning.kinematic import KinematicBatch
from agile_learning.policy import GaussianPolicyNet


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
        lo, hi = task.goal_cloud_box_m
        goal_m = (np.asarray(lo) + np.asarray(hi)) / 2
    r = run_episodes(task, net, 1, seed=0, goals_m=np.asarray(goal_m, dtype=float)[None], record=True)
    if not r["success"][0]:
        raise RuntimeError(f"task '{task.name}': the policy did not reach the goal {np.round(np.asarray(goal_m) * 1e3, 2).tolist()} mm in its rollout")
    pos = r["pos_m"][:, 0]  # (T+1, 3)
    psi = r["psi_rad"][:, 0]  # (T+1,)
    keep = np.ones(len(pos), dtype=bool)
    keep[1:] = (np.linalg.norm(np.diff(pos, axis=0), axis=1) > 0) | (np.abs(np.diff(psi)) > 0)
    pos, psi = pos[keep][::-1].copy(), psi[keep][::-1].copy()
    pos, psi = make_segments_free(task, pos, psi)
    pos, psi, t_s = subdivide_rotations(pos, psi, task.env.step_time_s)
    quats = np.zeros((len(psi), 4))
    quats[:, 0], quats[:, 3] = np.cos(psi / 2), np.sin(psi / 2)
    return NominalPath(task=task.name, policy_sha256=policy_sha256, t_s=t_s,
                       positions_m=pos, quats_wxyz=quats, frame="part")


MAX_ROTATION_PER_POINT_RAD = np.deg2rad(30.0)
SEGMENT_RESOLUTION_M = 2e-5  # 0.02 mm between checks along a segment


def _quats(psi: np.ndarray) -> np.ndarray:
    q = np.zeros((len(psi), 4))
    q[:, 0], q[:, 3] = np.cos(psi / 2), np.sin(psi / 2)
    return q


def segment_penetration_m(collider: BatchCollider, a_m, b_m, psi_a: float, psi_b: float) -> float:
    """Deepest MuJoCo penetration (m, <= 0) along the straight segment a -> b, sampled every 0.02 mm."""
    k = max(2, int(np.ceil(np.linalg.norm(np.asarray(b_m) - a_m) / SEGMENT_RESOLUTION_M)) + 1)
    f = np.linspace(0.0, 1.0, k)[:, None]
    pts = a_m + f * (np.asarray(b_m) - a_m)
    return float(collider.min_distance_m(pts, _quats(psi_a + f[:, 0] * (psi_b - psi_a))).min())


def make_segments_free(task, pos_m: np.ndarray, psi_rad: np.ndarray):
    """Make every straight segment between path points collision-free, not only the points.

    The environment checks the pose at the end of each step (like the
    paper's simulator), so a diagonal step may cut a corner of the part
    between two free poses. Such a segment is replaced by an L-shaped pair
    (lateral then axial, or axial then lateral), whichever is free. Raises
    RuntimeError if neither is.
    """
    tol = task.env.collision_tolerance_mm * 1e-3
    collider = BatchCollider(task.geoms(), 256, task.name)
    out_p, out_a = [pos_m[0]], [psi_rad[0]]
    for i in range(1, len(pos_m)):
        a, b, pa, pb = pos_m[i - 1], pos_m[i], psi_rad[i - 1], psi_rad[i]
        if segment_penetration_m(collider, a, b, pa, pb) >= -tol:
            out_p.append(b)
            out_a.append(pb)
            continue
        for corner in (np.array([b[0], b[1], a[2]]), np.array([a[0], a[1], b[2]])):
            pm = (pa + pb) / 2
            if (segment_penetration_m(collider, a, corner, pa, pm) >= -tol
                    and segment_penetration_m(collider, corner, b, pm, pb) >= -tol):
                out_p += [corner, b]
                out_a += [pm, pb]
                break
        else:
            raise RuntimeError(
                f"task '{task.name}': path segment {np.round(a * 1e3, 3).tolist()} -> "
                f"{np.round(b * 1e3, 3).tolist()} mm cuts through the part and cannot be straightened"
            )
    return np.array(out_p), np.array(out_a)


def subdivide_rotations(pos_m: np.ndarray, psi_rad: np.ndarray, step_time_s: float):
    """Split steps that turn more than 30 deg into equal sub-steps (linear in position and angle).

    A quaternion only encodes the angle modulo 2 pi and slerp takes the short
    way, so a path with half-turn steps would lose the direction of turning;
    inside the thread the sub-points lie exactly on the helix (height is
    linear in the angle). Returns positions (m, 3), angles (m,), times (m,).
    """
    out_p, out_a, out_t = [pos_m[:1]], [psi_rad[:1]], [np.zeros(1)]
    for i in range(1, len(pos_m)):
        k = max(1, int(np.ceil(abs(psi_rad[i] - psi_rad[i - 1]) / MAX_ROTATION_PER_POINT_RAD - 1e-9)))
        f = (np.arange(1, k + 1) / k)[:, None]
        out_p.append(pos_m[i - 1] + f * (pos_m[i] - pos_m[i - 1]))
        out_a.append(psi_rad[i - 1] + f[:, 0] * (psi_rad[i] - psi_rad[i - 1]))
        out_t.append((i - 1 + f[:, 0]) * step_time_s)
    return np.concatenate(out_p), np.concatenate(out_a), np.concatenate(out_t)

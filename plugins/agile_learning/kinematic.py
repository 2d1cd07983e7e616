"""The kinematic disassembly world, batched in numpy (no torch, no I/O).

The insertion object moves by bounded Cartesian displacements, without
dynamics (paper §III-B). Every episode starts at the assembled pose; the goal
is drawn from the task's goal cloud. A move whose end pose penetrates the
part deeper than the collision tolerance (MuJoCo decides) is blocked: the
object stays and the step costs ``r_c = -10``.

Action ``u`` in [-1, 1]^k maps to a displacement ``max_step * s(u)`` with a
joystick-like dead band ``s(u) = sign(u) max(0, |u| - b) / (1 - b)``: a
policy holds an axis exactly still inside a 0.1 mm fit while exploring the
others, and moves linearly (full speed at |u| = 1) outside the band.
Screwing adds ``u[3]`` -> rotation ``max_rotation * u[3]`` about z (no dead
band); while the thread is engaged (tip below the part's top face) the axial motion
is the helical advance ``pitch * dpsi / 2pi`` and any commanded axial
displacement beyond the thread tolerance — pulling the screw out of the
thread early — is a violation, blocked like a collision.

Rewards (paper eqs. 1-3): ``r_d = -||p_g - p_o||`` (in ``distance_unit_mm``),
``r_c = -10`` per blocked move, ``r_g = +1000`` when the tip is within the
goal tolerance (the episode terminates).

Only the pose at the end of a step is checked (as in the paper's simulator);
steps are shorter than the thinnest pair of features, so nothing tunnels, and
the nominal path re-checks its segments continuously
(:func:`agile_learning.rollout.make_segments_free`).
"""

from __future__ import annotations

import numpy as np

from agile_core.errors import ConfigError
from agile_core.collision import BatchCollider

MM = 1e-3
R_COLLISION = -10.0
R_GOAL = 1000.0
OBS_SCALE_M = 0.01  # observations in centimetres: O(1) inputs for the MLPs


def goal_cloud_box_m(task) -> tuple[np.ndarray, np.ndarray]:
    """(lo (3,), hi (3,)) of the goal cloud in the part frame, m (:class:`agile_core.interfaces.LearnableTask`)."""
    lo, hi = task.goal_cloud_box_m
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def _aabb(geoms: list[dict], body: str) -> tuple[np.ndarray, np.ndarray]:
    """Exact axis-aligned box (lo (3,), hi (3,)) of a body's box/cylinder/capsule geoms in its own frame."""
    from agile_core.geometry import matrix_from_pos_quat

    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in geoms:
        if g["body"] != body:
            continue
        T = matrix_from_pos_quat(g["pos_m"], g["quat_wxyz"])
        if g["type"] == "mesh":  # its vertices, placed by the geom pose
            from agile_core.task_scene import mesh_vertices_m

            v = mesh_vertices_m(g["mesh_file"]) @ T[:3, :3].T + T[:3, 3]
            lo, hi = np.minimum(lo, v.min(axis=0)), np.maximum(hi, v.max(axis=0))
            continue
        R, p, s = T[:3, :3], T[:3, 3], np.asarray(g["size_m"], dtype=float)
        if g["type"] == "box":
            half = np.abs(R) @ s
        elif g["type"] in ("cylinder", "capsule"):
            axis = R[:, 2]
            half_len = s[1] + (s[0] if g["type"] == "capsule" else 0.0)
            half = s[0] * np.sqrt(np.clip(1.0 - axis**2, 0.0, None)) + half_len * np.abs(axis)
        else:
            half = np.full(3, float(np.max(s)))
        lo, hi = np.minimum(lo, p - half), np.maximum(hi, p + half)
    return lo, hi


def validate_goal_cloud(task) -> None:
    """The object with its tip anywhere in the goal cloud must not touch the part.

    The extents are checked positive by the TaskSpec; here the box swept by
    the object's bounding box over the cloud (rotated freely about z) must
    not overlap the part's bounding box.
    """
    lo, hi = goal_cloud_box_m(task)
    geoms = task.geoms()
    part_lo, part_hi = _aabb(geoms, "part")
    obj_lo, obj_hi = _aabb(geoms, "object")
    r_xy = float(np.max(np.abs(np.concatenate([obj_lo[:2], obj_hi[:2]])))) * np.sqrt(2)
    swept_lo = lo + np.array([-r_xy, -r_xy, obj_lo[2]])
    swept_hi = hi + np.array([r_xy, r_xy, obj_hi[2]])
    if np.all(swept_lo < part_hi) and np.all(swept_hi > part_lo):
        raise ConfigError(
            f"{task.data_dir / 'task.yaml'}: goal_cloud intersects the target part (the object's lowest point in "
            f"the cloud is at z = {swept_lo[2] / MM:g} mm, the part's top at z = {part_hi[2] / MM:g} mm); "
            f"raise goal_cloud.center_mm or shrink goal_cloud.half_extent_mm"
        )


class KinematicBatch:
    """``n`` independent episodes of one task, stepped together."""

    def __init__(self, task, n: int, seed: int = 0, stagger: bool = False):
        validate_goal_cloud(task)
        env = task.env
        self.task = task
        self.n = n
        self.rng = np.random.default_rng(seed)
        self.collider = BatchCollider(task.geoms(), n, task.name)
        self.assembled_pos_m = np.asarray(task.assembled_pos_m, dtype=float)  # (3,)
        self.goal_lo_m, self.goal_hi_m = goal_cloud_box_m(task)
        self.max_step_m = env.max_step_mm * MM
        self.max_rot_rad = np.deg2rad(env.max_rotation_deg)
        self.max_steps = env.max_steps
        self.deadband = env.action_deadband
        self.tol_m = env.collision_tolerance_mm * MM
        self.goal_tol_m = env.goal_tolerance_mm * MM
        self.unit_m = env.distance_unit_mm * MM
        self.ws_m = np.asarray(env.workspace_half_extent_mm) * MM
        self.pitch_m = task.thread_pitch_m
        self.thread_tol_m = task.thread_tolerance_m
        self.unscrew_sign = task.unscrew_sign
        self.action_dim = 4 if self.pitch_m else 3
        self.obs_dim = 7 if self.pitch_m else 6
        self.pos_m = np.zeros((n, 3))
        self.psi_rad = np.zeros(n)  # rotation about the part z axis
        self.goal_m = np.zeros((n, 3))
        self.steps = np.zeros(n, dtype=np.int64)
        self.stagger = stagger
        # Per episode, the last pose the collider checked and the last one it passed, with their
        # distances: proposing the same pose again (standing still in the dead band, pushing the
        # same blocked move again) reuses the distance instead of asking MuJoCo again.
        self._memo = [(np.full((n, 3), np.nan), np.full(n, np.nan), np.zeros(n)) for _ in range(2)]
        self.reset()

    # -- state ---------------------------------------------------------------
    def sample_goals(self, k: int) -> np.ndarray:
        """(k, 3) goals uniform in the goal cloud."""
        return self.rng.uniform(self.goal_lo_m, self.goal_hi_m, size=(k, 3))

    def reset(self, mask: np.ndarray | None = None, goals_m: np.ndarray | None = None) -> None:
        """Put the masked episodes (all if None) back at the assembled pose with fresh goals."""
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        self.pos_m[idx] = self.assembled_pos_m
        self.psi_rad[idx] = 0.0
        self.goal_m[idx] = self.sample_goals(len(idx)) if goals_m is None else goals_m
        self.steps[idx] = 0
        if mask is None and self.stagger:
            # Training: spread the first truncations so a batch mixes all episode
            # phases instead of every env being in the hole at the same time.
            self.steps[:] = self.rng.integers(0, self.max_steps, self.n)

    def quats_wxyz(self, psi_rad: np.ndarray | None = None) -> np.ndarray:
        """(n, 4) object orientation: rotation psi about the part z axis."""
        psi = self.psi_rad if psi_rad is None else psi_rad
        q = np.zeros((len(psi), 4))
        q[:, 0] = np.cos(psi / 2)
        q[:, 3] = np.sin(psi / 2)
        return q

    def engaged(self) -> np.ndarray:
        """(n,) bool: the screw's thread is still in the tapped hole (tip below the top face)."""
        return self.pos_m[:, 2] < 0.0

    def observation(self) -> np.ndarray:
        """(n, obs_dim) float32: tip position and goal offset, part frame, in cm.

        Screwing adds the thread engagement (1 engaged, 0 free): where the
        thread ends, axial motion switches from forbidden to free, a step the
        position alone shows only at the 0.01 mm scale.
        """
        parts = [self.pos_m / OBS_SCALE_M, (self.goal_m - self.pos_m) / OBS_SCALE_M]
        if self.pitch_m:
            parts.append(self.engaged()[:, None].astype(float))
        return np.concatenate(parts, axis=1).astype(np.float32)

    # -- dynamics ------------------------------------------------------------
    def shape_action(self, action: np.ndarray) -> np.ndarray:
        """(n, k) policy output in [-1, 1] -> (n, k) fraction of the per-step bound.

        Translations have the dead band; the rotation (screwing) is linear, as
        no fit needs it held still and a slow turn must still turn.
        """
        u = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        b = self.deadband
        out = u.copy()
        out[:, :3] = np.sign(u[:, :3]) * np.clip((np.abs(u[:, :3]) - b) / (1.0 - b), 0.0, 1.0)
        return out

    def propose(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Target pose of each episode for ``action`` (n, k), and the thread violations (n,) bool."""
        u = self.shape_action(action)
        d_m = self.max_step_m * u[:, :3]
        new_pos = self.pos_m + d_m
        new_pos[:, :2] = np.clip(new_pos[:, :2], -self.ws_m[:2], self.ws_m[:2])
        new_pos[:, 2] = np.minimum(new_pos[:, 2], self.ws_m[2])
        new_psi = self.psi_rad.copy()
        violation = np.zeros(self.n, dtype=bool)
        if self.pitch_m:
            new_psi = self.psi_rad + self.max_rot_rad * u[:, 3]
            engaged = self.engaged()
            # On the helix the rotation alone sets the height; a commanded axial
            # move on top of it would strip the thread.
            helix_z = self.assembled_pos_m[2] + self.unscrew_sign * self.pitch_m * new_psi / (2 * np.pi)
            new_pos[:, 2] = np.where(engaged, helix_z, new_pos[:, 2])
            violation = engaged & (np.abs(d_m[:, 2]) > self.thread_tol_m)
            # Re-entering the thread from outside (cross-threading) is not modelled: forbidden.
            violation |= ~engaged & (new_pos[:, 2] < 0.0)
        return new_pos, new_psi, violation

    def distance_m(self, pos_m: np.ndarray, psi_rad: np.ndarray) -> np.ndarray:
        """(n,) the collider's signed distance of each episode's pose (n, 3), (n,).

        Bit for bit what ``collider.min_distance_m`` returns: a pose equal to
        one this episode had checked before (the last checked, or the last
        found free) takes that distance, as MuJoCo gives the same pose in
        the same copy the same distance; only the others are checked.
        """
        dist = np.zeros(self.n)
        known = np.zeros(self.n, dtype=bool)
        for m_pos, m_psi, m_dist in self._memo:
            hit = ~known & (pos_m == m_pos).all(axis=1) & (psi_rad == m_psi)
            dist[hit] = m_dist[hit]
            known |= hit
        todo = ~known
        if todo.any():
            dist[todo] = self.collider.min_distance_m(pos_m, self.quats_wxyz(psi_rad), active=todo)[todo]
            checked, free = self._memo
            checked[0][todo], checked[1][todo], checked[2][todo] = pos_m[todo], psi_rad[todo], dist[todo]
            passed = todo & (dist >= -self.tol_m)
            free[0][passed], free[1][passed], free[2][passed] = pos_m[passed], psi_rad[passed], dist[passed]
        return dist

    def step(self, action: np.ndarray) -> dict[str, np.ndarray]:
        """Advance every episode by one action (n, k); returns per-episode arrays (n,).

        Keys: reward, terminated (goal reached), truncated (max steps),
        blocked (move rejected), success (= terminated).
        """
        new_pos, new_psi, violation = self.propose(action)
        dist = self.distance_m(new_pos, new_psi)
        blocked = violation | (dist < -self.tol_m)
        ok = ~blocked
        self.pos_m[ok] = new_pos[ok]
        self.psi_rad[ok] = new_psi[ok]
        self.steps += 1
        d_goal = np.linalg.norm(self.goal_m - self.pos_m, axis=1)
        success = d_goal < self.goal_tol_m
        reward = -d_goal / self.unit_m + np.where(blocked, R_COLLISION, 0.0) + np.where(success, R_GOAL, 0.0)
        truncated = ~success & (self.steps >= self.max_steps)
        return {"reward": reward, "terminated": success, "truncated": truncated, "blocked": blocked, "success": success}

"""Damped least-squares IK on the physics scene itself (for paths no robot plugin solved).

The robot plugin's IK (pinocchio) is authoritative for feasibility; this one
only gives a start configuration and a posture reference when the physics
check is driven directly (tests, the stiffness check).
"""

from __future__ import annotations

import mujoco
import numpy as np

from agile_physics.controller import rotation_error_world
from agile_physics.scene import Scene


def solve_site_ik(
    scene: Scene, T_world_target: np.ndarray, q_init: np.ndarray, iters: int = 300, tol_m: float = 1e-7
) -> tuple[np.ndarray, float]:
    """(q (dof,), position residual in m) bringing the object frame to ``T_world_target`` (4, 4)."""
    m, d = scene.model, scene.data
    q = np.array(q_init, dtype=float)
    lo, hi = m.jnt_range[m.dof_jntid[scene.dof_adr]].T
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    err = np.inf
    for _ in range(iters):
        d.qpos[scene.qpos_adr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        p = d.site_xpos[scene.site_id]
        R = d.site_xmat[scene.site_id].reshape(3, 3)
        e = np.concatenate([T_world_target[:3, 3] - p, rotation_error_world(T_world_target[:3, :3], R)])
        err = float(np.linalg.norm(e[:3]))
        if err < tol_m and np.linalg.norm(e[3:]) < 1e-6:
            break
        mujoco.mj_jacSite(m, d, jacp, jacr, scene.site_id)
        J = np.vstack([jacp[:, scene.dof_adr], jacr[:, scene.dof_adr]])
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), e)
        q = np.clip(q + dq, lo, hi)
    scene.set_q(q)
    return q, err

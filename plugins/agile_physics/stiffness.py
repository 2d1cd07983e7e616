"""Measure the closed-loop Cartesian stiffness of a scene's controller.

Holds a fixed set-point, pushes the object frame with a known external force
(``mj_applyFT`` at the tip, through ``qfrc_applied``), lets the arm settle
and reads the displacement: ``k = |F| / (Δx · F̂)``. Joint friction loss,
damping, armature, actuator limits and the discrete-time loop all act, so
this measures the *physical* stiffness, not the commanded gain.
"""

from __future__ import annotations

import mujoco
import numpy as np

from agile_physics.controller import ImpedanceGains, impedance_torque, rotation_error_world
from agile_physics.scene import Scene


def _settle(scene: Scene, gains: ImpedanceGains, T_des: np.ndarray, q_ref: np.ndarray, steps: int) -> None:
    m, d = scene.model, scene.data
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    M_full = np.zeros((m.nv, m.nv))
    act = scene.actuator_ids
    lo, hi = m.actuator_ctrlrange[act, 0], m.actuator_ctrlrange[act, 1]
    zero6 = np.zeros(6)
    for _ in range(steps):
        mujoco.mj_step1(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, scene.site_id)
        J = np.vstack([jacp[:, scene.dof_adr], jacr[:, scene.dof_adr]])
        mujoco.mj_fullM(m, M_full, d.qM)
        M = M_full[np.ix_(scene.dof_adr, scene.dof_adr)]
        p = d.site_xpos[scene.site_id]
        R = d.site_xmat[scene.site_id].reshape(3, 3)
        qd = d.qvel[scene.dof_adr]
        dx = np.concatenate([T_des[:3, 3] - p, rotation_error_world(T_des[:3, :3], R)])
        tau = impedance_torque(gains, J, M, d.qfrc_bias[scene.dof_adr], dx, J @ qd, zero6, d.qpos[scene.qpos_adr], qd, q_ref)
        d.ctrl[act] = np.clip(tau, lo, hi)
        mujoco.mj_step2(m, d)


def measure_stiffness_n_per_m(
    scene: Scene, gains: ImpedanceGains, q: np.ndarray, force_world_n: np.ndarray, settle_s: float = 1.5
) -> float:
    """Stiffness (N/m) along ``force_world_n`` (3,) at configuration ``q`` (object out of contact)."""
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    scene.set_q(q)
    T_des = scene.T_world_site()
    steps = int(settle_s / m.opt.timestep)
    _settle(scene, gains, T_des, q, steps)  # unloaded equilibrium (friction loss may leave a tiny offset)
    p0 = d.site_xpos[scene.site_id].copy()
    F = np.asarray(force_world_n, dtype=float)
    d.qfrc_applied[:] = 0.0
    mujoco.mj_applyFT(m, d, F, np.zeros(3), d.site_xpos[scene.site_id].copy(), scene.object_body_id, d.qfrc_applied)
    # The applied point moves with the arm by a few mm; the wrench is re-applied at the new point each step.
    qfrc = np.zeros(m.nv)
    for _ in range(steps // 50):
        _settle(scene, gains, T_des, q, 50)
        qfrc[:] = 0.0
        mujoco.mj_applyFT(m, d, F, np.zeros(3), d.site_xpos[scene.site_id].copy(), scene.object_body_id, qfrc)
        d.qfrc_applied[:] = qfrc
    disp = d.site_xpos[scene.site_id] - p0
    d.qfrc_applied[:] = 0.0
    return float(np.linalg.norm(F) ** 2 / (disp @ F))

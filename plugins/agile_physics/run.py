"""One seeded physics run: track the commanded object path under impedance control.

The loop uses ``mj_step1`` (kinematics, inertia, bias, collision detection for
the current state) → control law → ``mj_step2`` (constraint solve,
integration), so the torques are computed from the same state they act on;
contact forces are read after ``mj_step2`` for the contacts of that step.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from agile_core.path_timing import smoothstep_time_s
from agile_physics.controller import ImpedanceGains, impedance_torque, rotation_error_world
from agile_physics.scene import Scene
from agile_physics.trajectory import sample_joint_path, sample_path

DEFAULT_SETTLE_S = 0.3  # hold the start pose: the controller absorbs the repeatability offset before moving
DEFAULT_HOLD_S = 0.5  # hold the assembled pose: the object settles before success is judged
DEFAULT_MAX_FORCE_N = 2000.0  # beyond any force these stiffnesses can produce on a cm-scale path: instability
DEFAULT_MAX_JOINT_SPEED_RAD_S = 20.0


@dataclass
class RunResult:
    """Measurements of one run (forces in N, lengths in mm, times in s)."""

    seed: int
    status: str  # "ok" | "unstable"
    reason: str = ""
    success: bool = False
    touched: bool = False
    peak_contact_force_n: float = float("nan")  # raw, per step: includes impacts at first touch
    mean_contact_force_n: float = float("nan")  # time average over the whole run (zero out of contact)
    contact_fraction: float = float("nan")  # fraction of steps with object-part contact
    hold_contact_force_n: float = float("nan")  # mean over the final hold: quasi-static, Hooke's law
    max_deviation_mm: float = float("nan")  # |p - p_nominal| over the run, nominal = planned for the measured part
    rms_deviation_mm: float = float("nan")
    final_error_mm: float = float("nan")  # |p_final - p_assembled| w.r.t. the TRUE part
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    localization_mm: list[float] = field(default_factory=list)
    robot_offset_mm: list[float] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)


def contact_force_on_object_world(scene: Scene, f6: np.ndarray) -> tuple[np.ndarray, int]:
    """(3,) net contact force the part exerts on the object (world frame), and the contact count."""
    m, d = scene.model, scene.data
    total = np.zeros(3)
    n = 0
    obj = scene.object_body_id
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if obj not in (b1, b2) or scene.part_body_id not in (b1, b2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f_world = c.frame.reshape(3, 3).T @ f6[:3]  # force of geom1 on geom2, in world coordinates
        total += f_world if b2 == obj else -f_world
        n += 1
    return total, n


def execute(
    scene: Scene,
    gains: ImpedanceGains,
    T_cmd: np.ndarray,  # (n, 4, 4) commanded object poses (world), errors included
    times_s: np.ndarray,  # (n,)
    q_start: np.ndarray,  # (dof,) initial arm configuration (IK of the path start)
    q_path: np.ndarray | None,  # (n, dof) posture reference for the null space, or None
    T_nominal: np.ndarray,  # (n, 4, 4) planned object poses (measured part), for the deviation
    T_goal_true: np.ndarray,  # (4, 4) assembled object pose at the TRUE part
    success_tol_m: float,
    seed: int = 0,
    settle_s: float = DEFAULT_SETTLE_S,
    hold_s: float = DEFAULT_HOLD_S,
    max_force_n: float = DEFAULT_MAX_FORCE_N,
) -> RunResult:
    """Simulate one run and measure it; an unstable run is stopped and returned with ``status="unstable"``."""
    m, d = scene.model, scene.data
    wall0 = time.perf_counter()
    mujoco.mj_resetData(m, d)
    scene.set_q(q_start)
    dt = m.opt.timestep
    n_steps = int(np.ceil((settle_s + times_s[-1] + hold_s) / dt))
    t_path = np.arange(n_steps) * dt - settle_s  # path clock: negative while settling
    # The cell's clock (agile_core.path_timing, shared with the deviation model): a smoothstep starts and ends
    # the motion at rest.
    T_end = times_s[-1]
    t_warp = smoothstep_time_s(t_path, T_end)
    T_des, twist_des = sample_path(T_cmd, times_s, t_warp, clock_s=t_path)
    accel_des = np.zeros_like(twist_des)  # (n_steps, 6) feed-forward acceleration of the commanded motion
    accel_des[1:] = np.diff(twist_des, axis=0) / dt
    T_nom, _ = sample_path(T_nominal, times_s, t_warp, clock_s=t_path)
    q_ref = sample_joint_path(q_path, times_s, t_warp) if q_path is not None else np.repeat(q_start[None], n_steps, 0)

    dof_adr, qpos_adr, act = scene.dof_adr, scene.qpos_adr, scene.actuator_ids
    lo, hi = m.actuator_ctrlrange[act, 0], m.actuator_ctrlrange[act, 1]
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    M_full = np.zeros((m.nv, m.nv))
    f6 = np.zeros(6)
    J = np.zeros((6, len(dof_adr)))
    arm_only = m.nv == len(dof_adr) and np.array_equal(dof_adr, np.arange(m.nv))  # the usual scene: no other dofs
    force = np.zeros(n_steps)
    n_contacts = np.zeros(n_steps, dtype=int)
    dev = np.zeros(n_steps)
    result = RunResult(seed=seed, status="ok")
    k_done = n_steps
    for k in range(n_steps):
        mujoco.mj_step1(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, scene.site_id)
        J[:3], J[3:] = jacp[:, dof_adr], jacr[:, dof_adr]
        mujoco.mj_fullM(m, M_full, d.qM)
        M = M_full if arm_only else M_full[np.ix_(dof_adr, dof_adr)]
        p = d.site_xpos[scene.site_id]
        R = d.site_xmat[scene.site_id].reshape(3, 3)
        qd = d.qvel[dof_adr]
        dx = np.concatenate([T_des[k, :3, 3] - p, rotation_error_world(T_des[k, :3, :3], R)])
        tau = impedance_torque(gains, J, M, d.qfrc_bias[dof_adr], dx, J @ qd, twist_des[k], d.qpos[qpos_adr], qd, q_ref[k],
                              accel_des[k])
        d.ctrl[act] = np.clip(tau, lo, hi)
        dev[k] = np.linalg.norm(p - T_nom[k, :3, 3])
        mujoco.mj_step2(m, d)
        f, nc = contact_force_on_object_world(scene, f6)
        force[k], n_contacts[k] = np.linalg.norm(f), nc
        bad = None
        if not np.isfinite(force[k] + d.qpos.sum() + d.qvel.sum()):
            bad = f"NaN in the state at t = {k * dt:.3f} s"
        elif d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            bad = f"MuJoCo reported bad accelerations at t = {k * dt:.3f} s"
        elif force[k] > max_force_n:
            bad = f"contact force {force[k]:.0f} N exceeded {max_force_n:.0f} N at t = {k * dt:.3f} s"
        elif np.max(np.abs(d.qvel[dof_adr])) > DEFAULT_MAX_JOINT_SPEED_RAD_S:
            bad = f"joint speed {np.max(np.abs(d.qvel[dof_adr])):.1f} rad/s at t = {k * dt:.3f} s"
        if bad:
            result.status, result.reason = "unstable", bad
            k_done = k + 1
            break
    result.sim_time_s = k_done * dt
    result.wall_time_s = time.perf_counter() - wall0
    if result.status != "ok":
        return result
    p_final = d.site_xpos[scene.site_id].copy()
    result.final_error_mm = float(np.linalg.norm(p_final - T_goal_true[:3, 3]) * 1e3)
    result.success = bool(result.final_error_mm <= success_tol_m * 1e3)
    result.touched = bool(n_contacts.any())
    result.peak_contact_force_n = float(force.max())
    result.mean_contact_force_n = float(force.mean())
    result.contact_fraction = float((n_contacts > 0).mean())
    result.hold_contact_force_n = float(force[t_path >= T_end].mean())
    moving = t_path >= 0.0  # deviation once the path starts (the settle phase only removes the init transient)
    result.max_deviation_mm = float(dev[moving].max() * 1e3)
    result.rms_deviation_mm = float(np.sqrt(np.mean(dev[moving] ** 2)) * 1e3)
    return result

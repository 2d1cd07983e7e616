"""Damped-least-squares IK (CLIK) along a path of flange poses.

All poses here are in the robot's base frame. The error is the world-aligned
twist ``e = [p_t - p; log3(R_t R^T)]``; the step is
``dq = J^T (J J^T + lambda^2 I)^-1 e`` with damping that grows with the error
(far from the solution: stable; close to it: Gauss-Newton, quadratic
convergence), a joint-step clamp, and joints clipped to their limits after
every step so a solution never leaves the robot's range.

The first pose is solved from several seeds (the caller's, the home posture,
then deterministic random postures) with a null-space pull towards home, so
the path starts in a comfortable posture; every later pose is warm-started
from its predecessor without the pull, which keeps the joint path continuous
and costs 2-3 iterations per 2 mm step.

A pose counts as reached only when its residuals are within
``IKOptions.pos_tol_m`` / ``rot_tol_rad``; the best configuration found is
returned either way so the caller can report by how much it missed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from agile_robosuite.kinematics import ArmKinematics


@dataclass(frozen=True)
class IKOptions:
    """Solver and verdict settings (SI units: m, rad)."""

    pos_tol_m: float = 1e-5  # a pose is reached within 0.01 mm ...
    rot_tol_rad: float = 1e-4  # ... and 0.006 degrees
    fine_pos_m: float = 1e-9  # iterate on to this so reported residuals are ~0
    fine_rot_rad: float = 1e-8
    damping: float = 1e-3  # lambda at zero error
    damping_per_error: float = 0.1  # lambda^2 += (this * |e|)^2
    max_step_rad: float = 0.25  # per-iteration joint step clamp
    max_iter_track: int = 60  # warm-started path points
    max_iter_seed: int = 400  # first point, per seed
    n_seeds: int = 12
    nullspace_gain: float = 0.2  # pull towards home while seeding (redundant arms)
    limit_zone_rad: float = 0.2  # while tracking, redundant arms push joints out of this zone ...
    limit_gain: float = 0.5  # ... in the null space, by this fraction of the intrusion per point
    stall_iters: int = 25  # give up when the error has not improved for this long
    limit_margin_rad: float = 0.01  # closer than this to a limit = "at its limit"
    min_manipulability: float = 1e-3  # Yoshikawa sqrt(det J J^T) below this = near a singularity
    max_joint_step_rad: float = 0.35  # a larger jump between consecutive points = branch switch
    seed: int = 0  # of the random seed postures (deterministic)


@dataclass
class PoseSolution:
    q: np.ndarray  # (dof,)
    pos_residual_m: float
    rot_residual_rad: float
    iterations: int

    def reached(self, opts: IKOptions) -> bool:
        return self.pos_residual_m <= opts.pos_tol_m and self.rot_residual_rad <= opts.rot_tol_rad


def solve_pose(
    kin: ArmKinematics,
    q0: np.ndarray,
    R_target: np.ndarray,
    p_target: np.ndarray,
    opts: IKOptions,
    max_iter: int,
    q_rest: np.ndarray | None = None,
    nullspace_gain: float = 0.0,
    spin_axis_flange: np.ndarray | None = None,
    avoid_limits: bool = False,
    point_flange: np.ndarray | None = None,
) -> PoseSolution:
    """DLS iterations from ``q0`` to the base-frame flange pose (R_target (3,3), p_target (3,)).

    ``avoid_limits``: on the first iteration, move joints that are within
    ``opts.limit_zone_rad`` of a limit away from it in the task's null space
    (only redundant arms have one); later iterations remove what leaks into
    the task.

    ``spin_axis_flange`` (3,) unit: the rotation about this flange-fixed axis is
    left free (a 5-D task: the tool spins, e.g. a nutrunner driving a screw);
    the orientation error is then the tilt between the current and target axis.
    ``point_flange`` (3,): the controlled point (default the flange origin);
    with a free spin it must be a point on the spin axis (the object origin),
    or the spin would move it.
    """
    model, data, fid = kin.model, kin.data, kin.frame_id
    lo, hi = kin.q_lower_rad, kin.q_upper_rad
    lam0_sq = opts.damping**2
    c_sq = opts.damping_per_error**2
    eye6 = np.eye(6)
    e = np.empty(6)
    q = np.clip(np.asarray(q0, dtype=float), lo, hi)
    best_q, best_pos, best_rot, best_cost, best_it = q, np.inf, np.inf, np.inf, 0
    it = 0
    for it in range(max_iter + 1):
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        M = data.oMf[fid]
        if point_flange is None:
            e[:3] = p_target - M.translation
        else:
            r = M.rotation @ point_flange
            e[:3] = p_target - (M.translation + r)
            # v_point = v + w x r = v - skew(r) w
            J = J.copy()
            J[:3] -= np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]) @ J[3:]
        if spin_axis_flange is None:
            e[3:] = pin.log3(R_target @ M.rotation.T)
        else:
            a_cur = M.rotation @ spin_axis_flange
            a_tgt = R_target @ spin_axis_flange
            # a_cur × a_tgt written out: np.cross costs ~70 µs on 3-vectors, the whole iteration ~100 µs
            cross = np.array([a_cur[1] * a_tgt[2] - a_cur[2] * a_tgt[1], a_cur[2] * a_tgt[0] - a_cur[0] * a_tgt[2],
                              a_cur[0] * a_tgt[1] - a_cur[1] * a_tgt[0]])
            # The tilt vector, with the exact angle (asin alone saturates at 90 degrees).
            s_norm = np.sqrt(cross @ cross)
            e[3:] = cross * (np.arctan2(s_norm, a_cur @ a_tgt) / s_norm) if s_norm > 1e-15 else 0.0
            # Remove the spin about the axis from the angular rows: it no longer costs anything.
            if point_flange is None:
                J = J.copy()
            J[3:] -= a_cur[:, None] * (a_cur @ J[3:])[None, :]
        err_sq = e @ e
        pos = np.sqrt(e[:3] @ e[:3])
        rot = np.sqrt(e[3:] @ e[3:])
        # 0.1 m per rad: a 1 degree miss weighs like 1.7 mm when choosing the best iterate.
        cost = pos + 0.1 * rot
        if cost < best_cost * (1.0 - 1e-9):
            best_q, best_pos, best_rot, best_cost, best_it = q, pos, rot, cost, it
        if (pos <= opts.fine_pos_m and rot <= opts.fine_rot_rad) or it == max_iter:
            break
        if it - best_it > opts.stall_iters:
            break
        A = J @ J.T
        A += (lam0_sq + c_sq * err_sq) * eye6
        dq = J.T @ np.linalg.solve(A, e)
        z = None
        if nullspace_gain:
            z = nullspace_gain * (q_rest - q)
        elif avoid_limits and it == 0:
            zone = opts.limit_zone_rad
            intrude_lo = zone - (q - lo)  # > 0 inside the zone above the lower limit
            intrude_hi = zone - (hi - q)
            if intrude_lo.max() > 0.0 or intrude_hi.max() > 0.0:
                z = opts.limit_gain * (np.maximum(intrude_lo, 0.0) - np.maximum(intrude_hi, 0.0))
        if z is not None:
            # DLS null-space projector: (I - J^+ J) z with J^+ = J^T A^-1.
            dq += z - J.T @ np.linalg.solve(A, J @ z)
        step = np.abs(dq).max()
        if step > opts.max_step_rad:
            dq *= opts.max_step_rad / step
        q = np.clip(q + dq, lo, hi)
    return PoseSolution(best_q.copy(), float(best_pos), float(best_rot), it)


def _seed_postures(kin: ArmKinematics, q_first: np.ndarray, q_home: np.ndarray, opts: IKOptions) -> list[np.ndarray]:
    lo = np.where(np.isfinite(kin.q_lower_rad), kin.q_lower_rad, -np.pi)
    hi = np.where(np.isfinite(kin.q_upper_rad), kin.q_upper_rad, np.pi)
    # Random seeds stay in the middle 80 % of each range: starting at a limit tends to stick there.
    mid, half = 0.5 * (lo + hi), 0.4 * (hi - lo)
    rng = np.random.default_rng(opts.seed)
    seeds = [q_first, q_home]
    seeds += [mid + half * rng.uniform(-1.0, 1.0, kin.dof) for _ in range(max(0, opts.n_seeds - 2))]
    return seeds


def _limit_clearance(kin: ArmKinematics, q: np.ndarray) -> float:
    return float(np.min(np.minimum(q - kin.q_lower_rad, kin.q_upper_rad - q)))


def solve_first(
    kin: ArmKinematics,
    q_first: np.ndarray,
    q_home: np.ndarray,
    R_target,
    p_target,
    opts: IKOptions,
    spin_axis_flange: np.ndarray | None = None,
    point_flange: np.ndarray | None = None,
) -> PoseSolution:
    """The first path pose, from several seeds; prefers a reached pose away from joint limits."""
    best: PoseSolution | None = None
    fallback: PoseSolution | None = None
    for q0 in _seed_postures(kin, q_first, q_home, opts):
        sol = solve_pose(
            kin, q0, R_target, p_target, opts, opts.max_iter_seed, q_home, opts.nullspace_gain, spin_axis_flange,
            point_flange=point_flange,
        )
        # The damped null-space pull leaks into the task at the 1e-6 level: polish without it.
        sol = solve_pose(
            kin, sol.q, R_target, p_target, opts, opts.max_iter_track, spin_axis_flange=spin_axis_flange,
            point_flange=point_flange,
        )
        if sol.reached(opts):
            if _limit_clearance(kin, sol.q) > opts.limit_margin_rad:
                return sol
            best = best or sol
        elif fallback is None or sol.pos_residual_m + 0.1 * sol.rot_residual_rad < (
            fallback.pos_residual_m + 0.1 * fallback.rot_residual_rad
        ):
            fallback = sol
    return best or fallback  # type: ignore[return-value]


@dataclass
class PathSolution:
    q: np.ndarray  # (n, dof)
    pos_residual_m: np.ndarray  # (n,)
    rot_residual_rad: np.ndarray  # (n,)
    iterations: np.ndarray  # (n,) int


def solve_path(
    kin: ArmKinematics,
    R_targets: np.ndarray,
    p_targets: np.ndarray,
    q_start: np.ndarray,
    q_home: np.ndarray,
    opts: IKOptions,
    spin_axis_flange: np.ndarray | None = None,
    point_flange: np.ndarray | None = None,
) -> PathSolution:
    """IK for (n, 3, 3) flange rotations and (n, 3) positions of the controlled point, in the base frame.

    The controlled point is the flange origin, or ``point_flange`` (3,) in flange coordinates.
    """
    n = len(p_targets)
    redundant = kin.dof > (5 if spin_axis_flange is not None else 6)
    q = np.zeros((n, kin.dof))
    pos = np.zeros(n)
    rot = np.zeros(n)
    iters = np.zeros(n, dtype=int)
    for k in range(n):
        if k == 0:
            sol = solve_first(kin, q_start, q_home, R_targets[0], p_targets[0], opts, spin_axis_flange, point_flange)
        else:
            sol = solve_pose(
                kin, q[k - 1], R_targets[k], p_targets[k], opts, opts.max_iter_track,
                spin_axis_flange=spin_axis_flange, avoid_limits=redundant, point_flange=point_flange,
            )
        q[k], pos[k], rot[k], iters[k] = sol.q, sol.pos_residual_m, sol.rot_residual_rad, sol.iterations
    return PathSolution(q, pos, rot, iters)

"""Where joint friction leaves the tool of an impedance-controlled arm: its quasi-static stick-slip (pure math).

The physics' controller (``agile_physics.controller``) pulls the tip toward the commanded pose with the task
spring ``K = diag(k I₃, k_r I₃)`` and a redundant arm's joints toward the solved path's posture with a
null-space spring ``k_p N`` (``N = I − Jᵀ J̄ᵀ``, the dynamically consistent projector). Coulomb friction
``f_j`` holds each joint until the springs' torque on it exceeds ``f_j``. Moving slowly (every solved path
point a command, nothing inertial), each command step moves the joints by the ``Δq`` that minimizes the
springs' energy plus the friction's work,

    ½ Δqᵀ K_q Δq − τᵀ Δq + Σ_j f_j |Δq_j|,   K_q = Jᵀ K J + k_p N_sym,  τ = Jᵀ K e + k_p N (q_ref − q),

(``e`` the tip's pose error, linearized twice per step). The L1 term leaves a joint that the springs barely
push at exactly zero -- it sticks -- with no threshold to choose; the others slide with their full band. This
is what a sliding wrench ``J̄ᵀ (f ⊙ sign(J̄ [u; 0]))`` (every joint sliding; the model's until 3674912) misses on
a 7-dof arm whose path barely turns some joints: measured in the physics on the peg, a Panda at 900 N/m trails the tip
by 11.7 / 9.2 mrad of tilt at the shipped Panda's base pose / 60° round the part, this model 11.8 / 9.1 mrad,
the sliding wrench 16.5 / 16.9 mrad (docs/physics.md §3a).

Each step's minimum is found exactly, by its sign pattern (which joints slide, which way): on the sliding
joints the energy is a quadratic, solved directly, and the pattern is right when the stuck joints' pushes are
inside their bands and the sliding ones keep their signs (an active-set method; coordinate descent is the
fallback should it ever not settle).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from agile_core.task_space import task_split, tip_jacobian

POSTURE_STIFFNESS_NM_PER_RAD = 10.0  # the null-space posture spring of the impedance controller (the physics' too)
NEWTON_STEPS = 2  # re-linearizations per path point (a third changes the paper robots' tilt by <= 0.012 mrad)
ACTIVE_SET_STEPS = 50  # sign-pattern steps per solve before the fallback (paper robots: <= 6, random dof 1-7: <= 11)
KKT_TOL = 1e-9  # how far past its band a stuck joint may be pushed, per N·m of the largest push or band (rounding)
FALLBACK_SWEEPS = 5000  # coordinate-descent sweeps of the fallback (the paper robots' steps converge in <= 500)
SMALL_ANGLE_RAD = 1e-3  # below it the rotation vector's angle / sin(angle/2) by its series (scipy's cut too)


def _energy(Kq: np.ndarray, tau: np.ndarray, f: np.ndarray, d: np.ndarray) -> float:
    """½ dᵀ Kq d − tauᵀ d + Σ f |d|: the springs' energy plus the friction's work of a joint step d (dof,)."""
    return float(0.5 * d @ Kq @ d - tau @ d + f @ np.abs(d))


def _active_set(Kq: np.ndarray, tau: np.ndarray, f: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, bool]:
    """(the step (dof,), whether it is the optimum): the feature-sign search of Lee et al. (NIPS 2006).

    The sign pattern ``s`` (dof,) (+1 / -1 a joint sliding that way, 0 stuck) starts as the warm start's. On
    a pattern the energy is the quadratic ``½ dᵀKd − (τ − f s)ᵀd`` of the sliding joints, minimized by one
    solve; walking there, the energy with the true ``|d|`` falls until the first sliding joint would reverse,
    so the lowest of the end and those reversal points (a joint there stops) is taken, and solved again on
    its pattern. Once a solve keeps every sign, the sliding joints balance exactly (``τ − K d = f s`` on
    them) and the stuck joint pushed furthest beyond its band starts sliding the way it is pushed; when none
    is, the KKT conditions hold and ``d`` is the unique optimum (Kq positive definite). Every step lowers the
    energy, so no pattern returns and the search ends: in practice in 2-6 steps, the bound a guard.
    """
    d = np.array(start, dtype=float)
    s = np.sign(d)  # (dof,)
    tol = KKT_TOL * max(float(np.max(np.abs(tau))), float(np.max(f)))  # N·m
    balanced = not s.any()  # d is its pattern's own solve (the zero step: nothing slides to balance)
    for _ in range(ACTIVE_SET_STEPS):
        slide = np.flatnonzero(s)  # (m,) the sliding joints
        if balanced:
            push = tau - Kq @ d  # (dof,) the springs' torque on each joint after the step d
            beyond = np.abs(push) - f  # (dof,) how far a stuck joint's push is outside its band
            beyond[slide] = -np.inf
            j = int(np.argmax(beyond))
            if beyond[j] <= tol:
                return d, True
            s[j] = np.sign(push[j])
            slide = np.flatnonzero(s)
        new = np.zeros_like(d)
        try:
            new[slide] = np.linalg.solve(Kq[slide][:, slide], tau[slide] - f[slide] * s[slide])
        except np.linalg.LinAlgError:  # a singular Kq (not positive definite): the fallback's case
            return d, False
        reverse = np.flatnonzero(d * new < 0)  # the sliding joints that would reverse on the way
        balanced = not reverse.size
        if reverse.size:
            best, lowest = new, _energy(Kq, tau, f, new)
            for r in reverse:
                at = d + d[r] / (d[r] - new[r]) * (new - d)
                at[r] = 0.0  # exactly where it stops, not a rounding off it
                energy = _energy(Kq, tau, f, at)
                if energy < lowest:
                    best, lowest = at, energy
            new = best
        d = new
        s = np.sign(d)
    return d, False


def _coordinate_descent(Kq: np.ndarray, tau: np.ndarray, f: np.ndarray, start: np.ndarray,
                        sweeps: int = FALLBACK_SWEEPS) -> np.ndarray:
    """argmin ½ dᵀ Kq d − tauᵀ d + Σ f |d| for a positive-definite (dof, dof) Kq, by coordinate descent (slow,
    linear convergence, but it cannot fail: every joint's update lowers the energy)."""
    d = np.array(start, dtype=float)
    diag = np.diag(Kq)
    for _ in range(sweeps):
        change = 0.0
        for j in range(len(d)):
            r = tau[j] - Kq[j] @ d + diag[j] * d[j]
            new = np.sign(r) * max(abs(r) - f[j], 0.0) / diag[j]
            change = max(change, abs(new - d[j]))
            d[j] = new
        if change < 1e-12:
            break
    return d


def _lasso(Kq: np.ndarray, tau: np.ndarray, f: np.ndarray, start: np.ndarray) -> np.ndarray:
    """argmin ½ dᵀ Kq d − tauᵀ d + Σ f |d| (dof,) for a positive-definite (dof, dof) Kq: exact, by the active set
    warm-started at ``start``; coordinate descent from where it stopped should it not settle or not be finite."""
    d, optimal = _active_set(Kq, tau, f, start)
    if optimal and np.all(np.isfinite(d)):
        return d
    return _coordinate_descent(Kq, tau, f, d if np.all(np.isfinite(d)) else start)


def _rotvec(R: np.ndarray) -> np.ndarray:
    """(3,) rotation vector (rad) of a (3, 3) rotation matrix, as scipy's ``Rotation.from_matrix(R).as_rotvec()``
    (whose object costs ~0.07 ms, three a path point). Shepperd's quaternion takes the largest of its four
    components' candidates, so no division loses precision at any angle, π included; the angle / sin(angle/2)
    scale goes by its series near 0."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    trace = r00 + r11 + r22
    if r00 >= r11 and r00 >= r22 and r00 >= trace:
        x, y, z, w = 1.0 - trace + 2.0 * r00, r10 + r01, r20 + r02, r21 - r12
    elif r11 >= r22 and r11 >= trace:
        x, y, z, w = r10 + r01, 1.0 - trace + 2.0 * r11, r21 + r12, r02 - r20
    elif r22 >= trace:
        x, y, z, w = r20 + r02, r21 + r12, 1.0 - trace + 2.0 * r22, r10 - r01
    else:
        x, y, z, w = r21 - r12, r02 - r20, r10 - r01, 1.0 + trace
    # q and -q are the same rotation: take w >= 0 (the angle in [0, π]); at π exactly, scipy's tie-break
    if w < 0 or (w == 0 and (x < 0 or (x == 0 and (y < 0 or (y == 0 and z < 0))))):
        x, y, z, w = -x, -y, -z, -w
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    angle = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), w)
    if angle <= SMALL_ANGLE_RAD:
        scale = 2.0 + angle**2 / 12.0 + 7.0 * angle**4 / 2880.0
    else:
        scale = angle / math.sin(0.5 * angle)
    return np.array([scale * x, scale * y, scale * z])


def quasi_static_path(q_ref: np.ndarray, fk: Callable, jacobian_world: Callable, inertia: Callable | None,
                      T_flange_tip: np.ndarray, k_n_per_m: float, rot_lever_m: float, frictionloss_nm: np.ndarray,
                      posture_nm_per_rad: float = POSTURE_STIFFNESS_NM_PER_RAD) -> tuple[np.ndarray, np.ndarray]:
    """The tip's pose error behind each command of a slowly followed path: ((n, 3) m, (n, 3) rad rotation vector).

    ``q_ref`` (n, dof) the solved path (each point's pose ``fk(q) T_flange_tip`` the command, its posture the
    null-space reference); ``fk(q)`` -> (4, 4) T_world_flange, ``jacobian_world(q)`` -> (6, dof) of the
    flange, ``inertia(q)`` -> (dof, dof) or None (the identity split). Returns the actual tip position minus
    the commanded one, and the rotation from the commanded orientation to the actual one, world axes.
    """
    q_ref = np.asarray(q_ref, dtype=float)
    n, dof = q_ref.shape
    f = np.asarray(frictionloss_nm, dtype=float)
    K = np.diag([k_n_per_m] * 3 + [k_n_per_m * rot_lever_m**2] * 3)
    q = q_ref[0].copy()
    # (NEWTON_STEPS, dof) each re-linearization's step at the last point, its warm start at this one: the first
    # is a point's whole move, the second a small correction; their sign patterns differ, each recurs
    steps = np.zeros((NEWTON_STEPS, dof))
    lag, turn = np.zeros((n, 3)), np.zeros((n, 3))
    for t in range(n):
        T_cmd = fk(q_ref[t]) @ T_flange_tip
        for newton in range(NEWTON_STEPS):
            T_flange = fk(q)
            T = T_flange @ T_flange_tip
            e = np.concatenate([T_cmd[:3, 3] - T[:3, 3], _rotvec(T_cmd[:3, :3] @ T[:3, :3].T)])  # (6,)
            J = tip_jacobian(np.asarray(jacobian_world(q), dtype=float)[None], (T[:3, 3] - T_flange[:3, 3])[None])
            MinvJt, A = task_split(J, None if inertia is None else np.asarray(inertia(q), dtype=float)[None])
            J = J[0]
            Jbar_t = np.linalg.solve(A[0], MinvJt[0].T)  # (6, dof) J̄ᵀ
            N = np.eye(dof) - J.T @ Jbar_t
            tau = J.T @ K @ e + posture_nm_per_rad * N @ (q_ref[t] - q)
            Kq = J.T @ K @ J + posture_nm_per_rad * 0.5 * (N + N.T)
            steps[newton] = _lasso(Kq, tau, f, steps[newton])
            q = q + steps[newton]
        T = fk(q) @ T_flange_tip
        lag[t] = T[:3, 3] - T_cmd[:3, 3]
        turn[t] = _rotvec(T[:3, :3] @ T_cmd[:3, :3].T)
    return lag, turn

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
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from agile_core.deviation import _task_split, tip_jacobian

POSTURE_STIFFNESS_NM_PER_RAD = 10.0  # the null-space posture spring of the impedance controller (the physics' too)
NEWTON_STEPS = 2  # re-linearizations per path point (a third changes the paper robots' tilt by <= 0.012 mrad)
LASSO_SWEEPS = 60  # coordinate-descent sweeps per solve, warm-started (optimality residual <= 0.004 N·m there)


def _lasso(Kq: np.ndarray, tau: np.ndarray, f: np.ndarray, start: np.ndarray) -> np.ndarray:
    """argmin ½ dᵀ Kq d − tauᵀ d + Σ f |d| for a positive-definite (dof, dof) Kq, by coordinate descent."""
    d = start.copy()
    diag = np.diag(Kq)
    for _ in range(LASSO_SWEEPS):
        change = 0.0
        for j in range(len(d)):
            r = tau[j] - Kq[j] @ d + diag[j] * d[j]
            new = np.sign(r) * max(abs(r) - f[j], 0.0) / diag[j]
            change = max(change, abs(new - d[j]))
            d[j] = new
        if change < 1e-12:
            break
    return d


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
    step = np.zeros(dof)
    lag, turn = np.zeros((n, 3)), np.zeros((n, 3))
    for t in range(n):
        T_cmd = fk(q_ref[t]) @ T_flange_tip
        for _ in range(NEWTON_STEPS):
            T_flange = fk(q)
            T = T_flange @ T_flange_tip
            e = np.concatenate([T_cmd[:3, 3] - T[:3, 3],
                                Rotation.from_matrix(T_cmd[:3, :3] @ T[:3, :3].T).as_rotvec()])
            J = tip_jacobian(np.asarray(jacobian_world(q), dtype=float)[None], (T[:3, 3] - T_flange[:3, 3])[None])
            MinvJt, A = _task_split(J, None if inertia is None else np.asarray(inertia(q), dtype=float)[None])
            J = J[0]
            Jbar_t = np.linalg.solve(A[0], MinvJt[0].T)  # (6, dof) J̄ᵀ
            N = np.eye(dof) - J.T @ Jbar_t
            tau = J.T @ K @ e + posture_nm_per_rad * N @ (q_ref[t] - q)
            Kq = J.T @ K @ J + posture_nm_per_rad * 0.5 * (N + N.T)
            step = _lasso(Kq, tau, f, step)
            q = q + step
        T = fk(q) @ T_flange_tip
        lag[t] = T[:3, 3] - T_cmd[:3, 3]
        turn[t] = Rotation.from_matrix(T[:3, :3] @ T_cmd[:3, :3].T).as_rotvec()
    return lag, turn

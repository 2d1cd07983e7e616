"""Cartesian impedance control through joint torques (pure math, no I/O).

``τ = Jᵀ(K·Δx + D·(ẋ_des − ẋ) + Λ·ẍ_des) + bias + N·τ_posture``

* ``J`` (6, dof) is the world-aligned Jacobian of the controlled point (the
  insertion object's frame origin, i.e. its tip), rows [linear; angular];
* ``K = diag(k_t I₃, k_r I₃)`` with ``k_t`` the robot YAML's
  ``stiffness_n_per_m`` and ``k_r = k_t · lever²`` (see :func:`stiffness_matrix`);
* ``D`` makes the closed loop critically damped in the task-space inertia
  ``Λ = (J M⁻¹ Jᵀ)⁻¹`` (factorization design ``D = Λ^½ K^½ + K^½ Λ^½``,
  exactly ``2√(k m)`` per axis when ``K`` is isotropic per block);
* ``Λ·ẍ_des`` feeds the commanded motion's own acceleration forward, so the
  arm's inertial coupling does not push the tip sideways while it moves
  (it is zero whenever the set-point is at rest, e.g. in the stiffness check);
* ``bias`` is MuJoCo's ``qfrc_bias`` (gravity + Coriolis, payload included);
* ``N = I − Jᵀ J̄ᵀ`` with the dynamically consistent inverse ``J̄ = M⁻¹JᵀΛ``
  projects a joint-space posture spring toward the robot-context IK path so
  redundant arms (7 dof) do not drift, without any force at the tip.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from agile_core.deviation import ROT_LEVER_M
from agile_core.stick_slip import POSTURE_STIFFNESS_NM_PER_RAD

DEFAULT_ROT_LEVER_M = ROT_LEVER_M  # k_r = k_t * lever^2 (agile_core.deviation: the model counts the same k_r)
DEFAULT_POSTURE_STIFFNESS_NM_PER_RAD = POSTURE_STIFFNESS_NM_PER_RAD  # the model's stick-slip counts the same spring


def stiffness_matrix(stiffness_n_per_m: float, lever_m: float = DEFAULT_ROT_LEVER_M) -> np.ndarray:
    """(6, 6) diag(k_t, k_t, k_t, k_r, k_r, k_r) with k_r = k_t · lever² (N·m/rad)."""
    k_t = float(stiffness_n_per_m)
    return np.diag([k_t] * 3 + [k_t * lever_m**2] * 3)


def _sqrtm_spd(A: np.ndarray, floor: float = 0.0) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (A + A.T))
    return (V * np.sqrt(np.maximum(w, floor))) @ V.T


def task_inertia(J: np.ndarray, M: np.ndarray, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(Λ (6, 6), M⁻¹ (dof, dof)). Near a singularity the inverse is damped by ``eps``."""
    Minv = np.linalg.inv(M)
    Linv = J @ Minv @ J.T
    w, V = np.linalg.eigh(0.5 * (Linv + Linv.T))
    Lam = (V / np.maximum(w, eps)) @ V.T
    return Lam, Minv


def critical_damping(Lam: np.ndarray, K: np.ndarray, zeta: float = 1.0) -> np.ndarray:
    """(6, 6) damping ``ζ(Λ^½ K^½ + K^½ Λ^½)``; with K = kI this is 2ζ√k Λ^½."""
    A = _sqrtm_spd(Lam)
    K1 = _sqrtm_spd(K)
    return zeta * (A @ K1 + K1 @ A)


def rotation_error_world(R_des: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(3,) rotation vector of ``R_des Rᵀ`` (world frame): the angular Δx."""
    E = R_des @ R.T
    cos = np.clip(0.5 * (np.trace(E) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos)
    axis2 = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])  # 2 sin(angle) * axis
    s = np.sin(angle)
    if s < 1e-9:
        # Small angle: the skew part is the rotation vector; near pi it is ill-posed but unreachable here.
        return 0.5 * axis2
    return angle / (2.0 * s) * axis2


@dataclass(frozen=True)
class ImpedanceGains:
    K: np.ndarray  # (6, 6) task stiffness
    zeta: float = 1.0
    posture_k_nm_per_rad: float = DEFAULT_POSTURE_STIFFNESS_NM_PER_RAD

    @cached_property
    def k_sqrt_diag(self) -> np.ndarray | None:
        """(6,) √K when K is diagonal (the fast path of the damping design), else None."""
        k = np.diag(self.K)
        return np.sqrt(k) if np.count_nonzero(self.K - np.diag(k)) == 0 else None


def impedance_torque(
    gains: ImpedanceGains,
    J: np.ndarray,  # (6, dof)
    M: np.ndarray,  # (dof, dof) joint inertia incl. armature
    bias: np.ndarray,  # (dof,) qfrc_bias
    dx: np.ndarray,  # (6,) [p_des - p; rotvec(R_des R^T)]
    twist: np.ndarray,  # (6,) current [v; w] of the controlled point
    twist_des: np.ndarray,  # (6,) desired [v; w]
    q: np.ndarray,  # (dof,)
    qdot: np.ndarray,  # (dof,)
    q_ref: np.ndarray | None = None,  # (dof,) posture reference for the null space
    accel_des: np.ndarray | None = None,  # (6,) desired acceleration (feed-forward Λ·a of the commanded motion)
) -> np.ndarray:
    """Joint torques (dof,) of the Cartesian impedance law in the module docstring."""
    Minv = np.linalg.inv(M)
    Linv = J @ Minv @ J.T
    # One eigendecomposition gives both Λ and Λ^½ (this runs every 2 ms step).
    w, V = np.linalg.eigh(0.5 * (Linv + Linv.T))
    w = np.maximum(w, 1e-6)
    Lam = (V / w) @ V.T
    A = (V / np.sqrt(w)) @ V.T  # Λ^½
    k1 = gains.k_sqrt_diag
    if k1 is not None:
        D = gains.zeta * (A * k1[None, :] + k1[:, None] * A)
    else:
        D = critical_damping(Lam, gains.K, gains.zeta)
    F = gains.K @ dx + D @ (twist_des - twist)  # (6,) task wrench at the controlled point
    if accel_des is not None:
        F = F + Lam @ accel_des
    tau = J.T @ F + bias
    dof = J.shape[1]
    if dof > 6 and q_ref is not None:
        kq = gains.posture_k_nm_per_rad
        # Critically damp the posture spring on the joint inertia diagonal.
        dq = 2.0 * np.sqrt(kq * np.diag(M))
        tau_post = kq * (q_ref - q) - dq * qdot
        Jbar = Minv @ J.T @ Lam  # (dof, 6)
        N = np.eye(dof) - J.T @ Jbar.T
        tau = tau + N @ tau_post
    return tau

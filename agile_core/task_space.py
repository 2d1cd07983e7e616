"""An arm's tip in task space: the tip Jacobian and the impedance controller's joint/tip split (pure math).

Shared by the deviation model (:mod:`agile_core.deviation`) and the controller's stick-slip
(:mod:`agile_core.stick_slip`), which both need the tip's Jacobian and the dynamically consistent split.
"""

from __future__ import annotations

import numpy as np


def tip_jacobian(J_flange: np.ndarray, r_flange_tip_world_m: np.ndarray) -> np.ndarray:
    """(n, 6, dof) flange Jacobians (linear rows first) -> (n, 6, dof) of a point offset by (n, 3) from the flange."""
    J = np.array(J_flange, dtype=float)
    r = np.asarray(r_flange_tip_world_m, dtype=float)
    # v_tip = v_flange + ω × r = v_flange − r × ω
    J[:, :3] -= np.cross(r[:, :, None], J[:, 3:], axis=1)
    return J


def task_split(J_tip: np.ndarray, M: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(M⁻¹Jᵀ (n, dof, 6), J M⁻¹ Jᵀ (n, 6, 6)): the controller's dynamically consistent split of joint and tip.

    ``M`` (n, dof, dof) the joint-space inertia; None: the identity (the minimum-norm split; exact for a
    6-dof arm, where J is square and the split does not depend on M).
    """
    Jt = np.swapaxes(J_tip, 1, 2)
    MinvJt = Jt if M is None else np.linalg.solve(M, Jt)
    return MinvJt, J_tip @ MinvJt + 1e-12 * np.eye(6)

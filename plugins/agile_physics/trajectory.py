"""Resample a pose path onto the simulation clock (pure math, no I/O)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp


def sample_path(T_path: np.ndarray, times_s: np.ndarray, t_query_s: np.ndarray, clock_s: np.ndarray | None = None):
    """Poses and twists of the path at path times ``t_query_s`` (m,), clamped at both ends.

    Returns ``(T (m, 4, 4), twist (m, 6))``: positions linear, rotations slerped,
    twist [v; w] (world) by finite differences of the samples over the wall
    clock ``clock_s`` (m,) (default: ``t_query_s`` itself; differs under a time warp).
    """
    tq = np.clip(t_query_s, times_s[0], times_s[-1])
    T = np.zeros((len(tq), 4, 4))
    T[:, 3, 3] = 1.0
    for k in range(3):
        T[:, k, 3] = np.interp(tq, times_s, T_path[:, k, 3])
    if len(times_s) > 1:
        R = Slerp(times_s, Rotation.from_matrix(T_path[:, :3, :3]))(tq)
    else:
        R = Rotation.from_matrix(np.repeat(T_path[:1, :3, :3], len(tq), axis=0))
    T[:, :3, :3] = R.as_matrix()
    twist = np.zeros((len(tq), 6))
    if len(tq) > 1:
        dt = np.diff(t_query_s if clock_s is None else clock_s)
        twist[:-1, :3] = np.diff(T[:, :3, 3], axis=0) / dt[:, None]
        twist[:-1, 3:] = (R[1:] * R[:-1].inv()).as_rotvec() / dt[:, None]
    return T, twist


def sample_joint_path(q_path: np.ndarray, times_s: np.ndarray, t_query_s: np.ndarray) -> np.ndarray:
    """(m, dof) joint path linearly interpolated at ``t_query_s``."""
    tq = np.clip(t_query_s, times_s[0], times_s[-1])
    return np.stack([np.interp(tq, times_s, q_path[:, j]) for j in range(q_path.shape[1])], axis=1)

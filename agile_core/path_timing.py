"""When the cell's robot is at each point of a path: the path's own timing, capped at an insertion speed.

One source of truth for the physics check's clock (:mod:`agile_physics.trajectory`) and the deviation model's
impact speed on a ledge (:mod:`agile_core.slide_off`). Pure math, no I/O.
"""

from __future__ import annotations

import numpy as np

DEFAULT_SPEED_LIMIT_M_PER_S = 0.01  # an insertion speed a cell would program; slower paths keep their own timing


def path_times_s(T_path: np.ndarray, t_s: np.ndarray | None, speed_limit_m_per_s: float) -> np.ndarray:
    """(n,) times for the (n, 4, 4) path: the given ``t_s`` stretched so no segment exceeds the speed limit."""
    n = len(T_path)
    seg_m = np.linalg.norm(np.diff(T_path[:, :3, 3], axis=0), axis=1)  # (n-1,)
    if t_s is None or len(t_s) != n:
        dt = np.maximum(seg_m / speed_limit_m_per_s, 1e-3)
    else:
        dt = np.maximum(np.diff(np.asarray(t_s, dtype=float)), 1e-6)
        dt = np.maximum(dt, seg_m / speed_limit_m_per_s)
    return np.concatenate([[0.0], np.cumsum(dt)])

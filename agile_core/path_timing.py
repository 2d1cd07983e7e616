"""When the cell's robot is at each point of a path: the path's own timing, capped at an insertion speed, run
through a smoothstep so the motion starts and ends at rest.

One source of truth for the physics check's clock (:mod:`agile_physics.run`) and the deviation model's impact
speed on a ledge (:mod:`agile_core.slide_off`). Pure math, no I/O.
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


def smoothstep_time_s(t_s: np.ndarray, duration_s: float) -> np.ndarray:
    """Path time at clock times ``t_s``: ``T u² (3 − 2u)``, ``u = t / T`` clipped to [0, 1], so the motion starts and
    ends at zero speed and peaks at 1.5× the path's own speed halfway (a program does not arrive at the
    assembled pose, often the hole's bottom, with an impact)."""
    T = float(duration_s)
    if not T > 0:
        return np.full(np.shape(t_s), max(T, 0.0))
    u = np.clip(np.asarray(t_s, dtype=float) / T, 0.0, 1.0)
    return T * u * u * (3.0 - 2.0 * u)


def smoothstep_rate(path_time_s: np.ndarray, duration_s: float) -> np.ndarray:
    """``d(path time)/d(clock)`` at the given path times, ``6 u (1 − u)``: the factor on the path's own speed."""
    T = float(duration_s)
    tau = np.clip(np.asarray(path_time_s, dtype=float) / T, 0.0, 1.0) if T > 0 else np.zeros(np.shape(path_time_s))
    # u solves u² (3 − 2u) = τ on [0, 1]: the smoothstep's inverse, u = ½ − sin(asin(1 − 2τ) / 3)
    u = 0.5 - np.sin(np.arcsin(1.0 - 2.0 * tau) / 3.0)
    return 6.0 * u * (1.0 - u)

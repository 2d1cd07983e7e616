"""Where the object can be across the fit's axis at its assembled pose: probed in the task's collision geometry.

The physical deviation model turns a lateral error into a wall force ``k · d`` with ``d`` the distance from
where the impedance holds the tip to the nearest place the part lets the object be. For a round fit that
place is a disk of half the clearance; a connector's socket is a slot, free on its release side and tight
toward its latch, and a plug held short of its seat meets the latch's lip. So the free region is measured,
not assumed: from the assembled pose raised by ``h`` along the axis (a part held short by friction or a
stall), the object is moved across the axis along ``N_DIRECTIONS`` rays (part frame, from +x) until it
penetrates the part (MuJoCo, :class:`agile_core.collision.BatchCollider`); the free stretch of each ray
gives the region's support function (:class:`agile_core.deviation.LateralRegion`). Robot-independent: one
probe per task geometry, cached per process.
"""

from __future__ import annotations

import json
from functools import lru_cache

import numpy as np

from agile_core.deviation import LateralRegion
from agile_core.geometry import quat_wxyz_from_matrix

N_DIRECTIONS = 32  # rays across the axis, evenly from the part's +x
N_HEIGHTS = 9  # the assembled pose and raised by up to the task's success tolerance, evenly
REACH_M = 5e-3  # farther across the axis than any localization error and friction trail of a cell (1 σ 0.3 mm)
SCAN_STEPS = 40  # poses per ray before the boundaries are bisected (REACH_M / 40 = 0.125 mm apart)
SCAN_CHUNK = 8  # scanned per round; a ray whose free stretch has ended is not scanned on
COPIES = 64  # scene copies per collision call (compiling grows with their square; 256 took 0.3 s)
BLOCKED_PER_CLEARANCE = 0.05  # penetration (share of the diametral clearance) that counts as touching


def _bisect(collider, start, direction, lo, hi, blocked_at_lo: bool, tol_m: float, quat, depth_limit):
    """Per ray, the travel between lo (state ``blocked_at_lo``) and hi (the other state) where it changes."""
    lo, hi = lo.copy(), hi.copy()
    while np.max(hi - lo) > tol_m:
        mid = 0.5 * (lo + hi)
        blocked = collider.min_distance_m(start + mid[:, None] * direction, quat) < depth_limit
        same = blocked == blocked_at_lo
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return lo, hi


def probe_lateral_region(geoms: list[dict], T_part_assembled: np.ndarray, clearance_m: float,
                         max_height_m: float) -> LateralRegion:
    """The lateral free region of the object at heights ``0 … max_height_m`` above its assembled pose.

    ``geoms``: the task's collision geometry (``Task.geoms()``); ``T_part_assembled`` (4, 4) the object in the
    part frame when assembled; the region is in the part frame's x, y (its z is the fit's axis, out).
    """
    from agile_core.collision import BatchCollider  # MuJoCo: only when a task is allocated, not at start-up

    T = np.asarray(T_part_assembled, dtype=float)
    heights = np.linspace(0.0, max(float(max_height_m), 0.0), N_HEIGHTS)  # (H,)
    phi = np.arange(N_DIRECTIONS) * (2.0 * np.pi / N_DIRECTIONS)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)  # (N, 2)
    H, N = len(heights), len(u)
    start = np.repeat(T[:3, 3][None] + heights[:, None] * T[:3, 2][None], N, axis=0)  # (H·N, 3) part frame
    direction = np.tile(np.column_stack([u, np.zeros(N)]), (H, 1))  # (H·N, 3): part x, y
    steps = np.linspace(0.0, REACH_M, SCAN_STEPS + 1)  # (M,)
    quat1 = quat_wxyz_from_matrix(T)  # (4,)
    collider = BatchCollider(geoms, COPIES, "free_region")
    quat = np.tile(quat1, (H * N, 1))
    # Touching is what the assembled pose already has, plus a small share of the clearance.
    base = min(0.0, float(collider.min_distance_m(T[:3, 3][None], quat1[None])[0]))
    tol = BLOCKED_PER_CLEARANCE * float(clearance_m)
    limit = base - tol
    blocked = np.zeros((H * N, len(steps)), dtype=bool)
    done = np.zeros(H * N, dtype=bool)
    for first in range(0, len(steps), SCAN_CHUNK):  # a ray is scanned on until its free stretch has ended
        cols = np.arange(first, min(first + SCAN_CHUNK, len(steps)))
        rays = np.flatnonzero(~done)
        if len(rays) == 0:
            break
        pts = start[rays, None, :] + steps[None, cols, None] * direction[rays, None, :]  # (r, c, 3)
        d = collider.min_distance_m(pts.reshape(-1, 3), np.tile(quat1, (pts.shape[0] * pts.shape[1], 1)))
        blocked[np.ix_(rays, cols)] = (d < limit).reshape(len(rays), len(cols))
        seen = np.arange(len(steps)) <= cols[-1]
        ended = (~blocked & seen).cumsum(axis=1) > 0  # free somewhere so far ...
        done = (ended & blocked & seen).any(axis=1)  # ... and blocked after it
    free = ~blocked
    has_free = free.any(axis=1)
    first_free = np.where(has_free, free.argmax(axis=1), 0)  # (R,)
    # The first blocked step after the first free one: the end of the ray's free stretch (none: the reach).
    after = blocked & (np.arange(len(steps))[None] > first_free[:, None])
    has_end = after.any(axis=1)
    first_end = np.where(has_end, after.argmax(axis=1), len(steps) - 1)
    a = steps[first_free]
    b = np.where(has_end, steps[first_end], np.inf)
    bis = 0.01 * float(clearance_m)
    starts_blocked = has_free & (first_free > 0)
    if starts_blocked.any():  # the free stretch begins past a blocked one: locate its beginning
        lo, hi = _bisect(collider, start, direction, steps[np.maximum(first_free - 1, 0)], a, True, bis, quat, limit)
        a = np.where(starts_blocked, hi, a)
    if has_end.any():
        lo, hi = _bisect(collider, start, direction, steps[np.maximum(first_end - 1, 0)],
                         np.where(has_end, b, REACH_M), False, bis, quat, limit)
        b = np.where(has_end, np.maximum(lo - tol, a), b)  # less the touching allowance, like the seat's probe
    a, b = a.reshape(H, N), b.reshape(H, N)
    has_free = has_free.reshape(H, N)
    return LateralRegion.from_rays(heights, u, np.where(has_free, a, np.nan), np.where(has_free, b, np.nan))


@lru_cache(maxsize=32)
def _cached(geoms_json: str, T_json: str, clearance_m: float, max_height_m: float) -> LateralRegion:
    return probe_lateral_region(json.loads(geoms_json), np.array(json.loads(T_json)), clearance_m, max_height_m)


def lateral_region(geoms: list[dict], T_part_assembled: np.ndarray, clearance_m: float,
                   max_height_m: float) -> LateralRegion:
    """:func:`probe_lateral_region`, cached per process by the geometry's exact values."""
    from agile_core.collision import geoms_key
    T = json.dumps(np.asarray(T_part_assembled, dtype=float).tolist())
    return _cached(geoms_key(geoms), T, float(clearance_m), float(max_height_m))

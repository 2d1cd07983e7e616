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
from functools import lru_cache, partial

import numpy as np

from agile_core.deviation import LateralRegion, Ledges
from agile_core.geometry import quat_wxyz_from_matrix

N_DIRECTIONS = 32  # rays across the axis, evenly from the part's +x
N_HEIGHTS = 9  # the assembled pose and raised by up to the task's success tolerance, evenly
REACH_M = 5e-3  # farther across the axis than any localization error and friction trail of a cell (1 σ 0.3 mm)
SCAN_STEPS = 40  # poses per ray before the boundaries are bisected (REACH_M / 40 = 0.125 mm apart)
SCAN_CHUNK = 8  # scanned per round; a ray whose free stretch has ended is not scanned on
COPIES = 64  # scene copies per collision call (compiling grows with their square; 256 took 0.3 s)
BLOCKED_PER_CLEARANCE = 0.05  # penetration (share of the diametral clearance) that counts as touching


def _bisect_boundary(as_hi, lo: np.ndarray, hi: np.ndarray, tol_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Per ray, the bracket (lo, hi) of width ≤ ``tol_m`` where a state changes: ``as_hi(x)`` (r,) is True where
    x is in the state of ``hi``."""
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    while len(lo) and np.max(hi - lo) > tol_m:
        mid = 0.5 * (lo + hi)
        at_hi = as_hi(mid)
        hi, lo = np.where(at_hi, mid, hi), np.where(at_hi, lo, mid)
    return lo, hi


def _bisect(collider, start, direction, lo, hi, blocked_at_lo: bool, tol_m: float, quat, depth_limit):
    """Per ray, the travel between lo (state ``blocked_at_lo``) and hi (the other state) where it changes."""
    return _bisect_boundary(
        lambda mid: (collider.min_distance_m(start + mid[:, None] * direction, quat) < depth_limit) != blocked_at_lo,
        lo, hi, tol_m)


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


# -- ledges along the way in -------------------------------------------------------------------------------
# A compliant tip offset across its motion slides along a wall (the wall's push is across the motion) but
# stops on a ledge (a face across the motion: the push is against it, inside the friction cone). Going in,
# the free stretch across the motion shrinks where the part starts to constrain the object; where it shrinks,
# the object offset into the lost band is swept along the motion until it first touches, and the touch is a
# ledge when MuJoCo's contact normal lies within the friction cone of the motion.
LEDGE_STEP_M = 5e-4  # along the way in, the free stretch is probed this far apart
LEDGE_SUBSTEPS = 16  # ... and a lost band is swept in this many steps (31 µm; smaller overlaps slide off)
AXIAL_MOTION_COS = 0.9  # a path segment counts as going in when it moves at least this much along the axis


def _free_lengths(collider, starts: np.ndarray, quats: np.ndarray, u: np.ndarray, limit: np.ndarray,
                  tol_m: float) -> np.ndarray:
    """(P, K) free travel of the object from each of P poses along K part-frame unit rays (≤ REACH_M; the reach
    when nothing blocks it), blocked meaning a contact deeper than ``limit`` (P,)."""
    P, K = len(starts), len(u)
    start = np.repeat(starts, K, axis=0)  # (P·K, 3)
    quat = np.repeat(quats, K, axis=0)
    direction = np.tile(np.column_stack([u, np.zeros(K)]), (P, 1))
    lim = np.repeat(limit, K)
    steps = np.linspace(0.0, REACH_M, SCAN_STEPS + 1)[1:]
    first = np.full(P * K, len(steps))  # index of the first blocked step (len: none)
    for a in range(0, len(steps), SCAN_CHUNK):
        rays = np.flatnonzero(first == len(steps))
        if len(rays) == 0:
            break
        cols = np.arange(a, min(a + SCAN_CHUNK, len(steps)))
        pts = start[rays, None] + steps[None, cols, None] * direction[rays, None]
        d = collider.min_distance_m(pts.reshape(-1, 3), np.repeat(quat[rays], len(cols), axis=0))
        hit = (d.reshape(len(rays), len(cols)) < lim[rays, None])
        first[rays] = np.where(hit.any(axis=1), cols[0] + hit.argmax(axis=1), len(steps))
    out = np.full(P * K, REACH_M)
    ended = first < len(steps)
    if ended.any():
        r = np.flatnonzero(ended)
        lo = np.where(first[r] > 0, steps[np.maximum(first[r] - 1, 0)], 0.0)
        out[r], _ = _bisect(collider, start[r], direction[r], lo, steps[first[r]], False, tol_m, quat[r], lim[r])
    return out.reshape(P, K)


def _goes_in(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the path segment a -> b (part frame) goes into the part along its axis, past the mouth."""
    step = b - a
    length = float(np.linalg.norm(step))
    return length > 1e-9 and -step[2] >= AXIAL_MOTION_COS * length and b[2] < 0.0


def probe_ledges(geoms: list[dict], positions_m: np.ndarray, quats_wxyz: np.ndarray, clearance_m: float,
                 friction: float) -> Ledges:
    """Where the object, offset across its motion, catches on the part on the way in (part frame).

    ``geoms``: the task's collision geometry with the cell's lead-in (:func:`agile_core.lead_in.with_lead_in`);
    ``positions_m`` (n, 3), ``quats_wxyz`` (n, 4): the nominal path of the object's tip in the part frame
    (+z out of the part); ``friction`` the contact's μ. Segments that go in along −z are probed every
    ``LEDGE_STEP_M``; a ledge found between two probes is assigned to the path point that ends the segment.
    """
    from agile_core.collision import BatchCollider

    p = np.asarray(positions_m, dtype=float)
    q = np.asarray(quats_wxyz, dtype=float)
    phi = np.arange(N_DIRECTIONS) * (2.0 * np.pi / N_DIRECTIONS)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)  # (K, 2)
    samples, seg_end, follows = [], [], []  # follows: the sample continues the previous one's way in
    going, travelled = False, 0.0  # in a run of going-in segments; along it since its last probe
    for i in range(1, len(p)):
        step = p[i] - p[i - 1]
        length = float(np.linalg.norm(step))
        if length < 1e-9:
            continue  # a turn on the spot (a screw's spin) neither breaks a run nor probes
        if not _goes_in(p[i - 1], p[i]):
            going = False  # not going in, or still above the part's mouth
            continue
        if not going:
            samples.append(p[i - 1])
            seg_end.append(i)
            follows.append(False)
            going, travelled = True, 0.0
        # Probes every LEDGE_STEP_M along the run (a screw's many short steps share them) and at its end.
        marks = np.arange(LEDGE_STEP_M - travelled, length + 1e-12, LEDGE_STEP_M)  # in (0, length]
        for f in marks / length:
            samples.append(p[i - 1] + f * step)
            seg_end.append(i)  # the first path point at or past the probe
            follows.append(True)
        travelled = travelled + length if len(marks) == 0 else length - marks[-1]
        last = next((j for j in range(i + 1, len(p)) if np.linalg.norm(p[j] - p[j - 1]) >= 1e-9), None)
        if (last is None or not _goes_in(p[last - 1], p[last])) and travelled > 1e-12:
            samples.append(p[i])
            seg_end.append(i)
            follows.append(True)
    empty = Ledges(np.zeros(0, dtype=int), np.zeros((0, 2)), np.zeros(0), np.zeros(0))
    if len(samples) < 2:
        return empty
    P = np.array(samples)  # (S, 3)
    ends = np.array(seg_end)
    Q = q[ends]
    collider = BatchCollider(geoms, COPIES, "ledges")
    tol = BLOCKED_PER_CLEARANCE * float(clearance_m)
    base = np.minimum(0.0, collider.min_distance_m(P, Q))  # the nominal path may graze (the env's tolerance)
    free = _free_lengths(collider, P, Q, u, base - tol, 0.01 * float(clearance_m))  # (S, K)
    cone = 1.0 / np.sqrt(1.0 + float(friction) ** 2)
    t = np.arange(LEDGE_SUBSTEPS + 1) / LEDGE_SUBSTEPS

    def caught(j: int, rays: np.ndarray, offset_m: np.ndarray) -> np.ndarray:
        """(r,) whether the object offset by ``offset_m`` along each ray, swept from probe j-1 to j, first touches
        a face across the motion (the part's push inside the friction cone of going back)."""
        motion = (P[j] - P[j - 1]) / np.linalg.norm(P[j] - P[j - 1])
        e = offset_m[:, None] * np.column_stack([u[rays], np.zeros(len(rays))])  # (r, 3)
        pts = (P[j - 1][None, None] + t[None, :, None] * (P[j] - P[j - 1])[None, None] + e[:, None]).reshape(-1, 3)
        d, n = collider.deepest_contact(pts, np.tile(Q[j], (len(pts), 1)))
        touch = (d < base[j] - tol).reshape(len(rays), len(t))
        first = np.where(touch.any(axis=1), touch.argmax(axis=1), 0)  # 0: never, or already at the start
        n_first = n.reshape(len(rays), len(t), 3)[np.arange(len(rays)), first]
        return (first > 0) & (n_first @ -motion >= cone)

    idx, nrm, sup, dep = [], [], [], []
    for j in range(1, len(P)):
        if not follows[j] or np.linalg.norm(P[j] - P[j - 1]) < 1e-12:
            continue
        lost = free[j - 1] - free[j]  # (K,) the band of offsets the part stops allowing between the probes
        rays = np.flatnonzero(lost > 2.0 * tol)
        if len(rays) == 0:
            continue
        # An offset at the band's far edge either catches or slides; where it catches, the boundary between
        # the band's near edge (free: it slides along) and it is bisected (a lead-in slides small overlaps).
        edge = caught(j, rays, free[j - 1, rays].copy())
        if not edge.any():
            continue
        rays = rays[edge]
        lo, _ = _bisect_boundary(partial(caught, j, rays), free[j, rays], free[j - 1, rays],
                                 0.01 * float(clearance_m))
        idx += [int(ends[j])] * len(rays)
        nrm += list(u[rays])
        sup += list(lo)
        dep += [float(-P[j, 2])] * len(rays)
    if not idx:
        return empty
    return Ledges(np.array(idx), np.array(nrm), np.array(sup), np.array(dep))


@lru_cache(maxsize=32)
def _cached_ledges(geoms_json: str, path_json: str, clearance_m: float, friction: float) -> Ledges:
    path = np.array(json.loads(path_json))
    return probe_ledges(json.loads(geoms_json), path[:, :3], path[:, 3:], clearance_m, friction)


def ledges(geoms: list[dict], positions_m: np.ndarray, quats_wxyz: np.ndarray, clearance_m: float,
           friction: float) -> Ledges:
    """:func:`probe_ledges` of the geoms with the cell's lead-in, cached per process by geometry and path."""
    from agile_core.collision import geoms_key
    from agile_core.lead_in import with_lead_in

    path = json.dumps(np.column_stack([positions_m, quats_wxyz]).tolist())
    return _cached_ledges(geoms_key(with_lead_in(geoms)), path, float(clearance_m), float(friction))

"""The fit of an insert in a part, from their meshes: penetration, free direction, frames, clearance.

Meshes are ``trimesh.Trimesh`` in metres. ``cad`` is the frame both files
share once the insert is at its assembled pose. The task frames follow
:mod:`agile_tasks.primitives`: the part frame has its origin at the mouth of
the hole on the axis, +z the direction the insert leaves along; the object
frame has its origin at the insert's tip on that axis, +z toward the held end,
and is parallel to the part frame when assembled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_SWEEP_STEPS = 40  # poses checked along each candidate direction
N_RAYS = 72  # directions in which the clearance is measured, per slice
SLICE_FRACTIONS = (0.15, 0.35, 0.5, 0.65, 0.85)  # heights of the clearance slices, tip (0) to mouth (1)


def _manifold(mesh):
    import manifold3d

    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
                                               tri_verts=np.asarray(mesh.faces, dtype=np.uint32)))


class Overlap:
    """Depth of the overlap of a part and an insert moved by an offset (both closed meshes, converted once)."""

    def __init__(self, part, insert, simplify_m: float = 0.0):
        self.part, self.insert = _manifold(part), _manifold(insert)
        if simplify_m > 0:  # fewer facets, surfaces moved by less than simplify_m: faster booleans
            self.part, self.insert = self.part.simplify(simplify_m), self.insert.simplify(simplify_m)

    def depth_m(self, offset_m=(0.0, 0.0, 0.0)) -> float:
        """2 × volume / area of the intersection (m), 0 if none.

        A thin overlap of thickness t over an area S has volume t·S and surface
        2S, so this is t for the overlaps a misplaced insert makes.
        """
        inter = self.part ^ self.insert.translate([float(v) for v in offset_m])
        vol = inter.volume()
        return 0.0 if not vol > 0 else float(2.0 * vol / inter.surface_area())


SEAT_SEARCH_M = 0.01  # how far past its placement the insert is pushed to find what stops it (farther: no seat)


def seat_distance_m(part, insert, direction_in, tolerance_m: float, reach_m: float = SEAT_SEARCH_M) -> float:
    """How far the insert moves on along ``direction_in`` (3,) from its placement before the part stops it (m).

    The first travel at which it penetrates the part by more than ``tolerance_m`` (bisection to 1 % of it),
    less that tolerance: 0 for an insert that rests on a seat (a blind hole's bottom, a head on the face);
    ``inf`` when nothing stops it within ``reach_m`` (a through-hole).
    """
    d = np.asarray(direction_in, dtype=float) / np.linalg.norm(direction_in)
    overlap = Overlap(part, insert)
    if overlap.depth_m(d * reach_m) <= tolerance_m:
        return float("inf")
    lo, hi = 0.0, reach_m
    while hi - lo > 0.01 * tolerance_m:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if overlap.depth_m(d * mid) > tolerance_m else (mid, hi)
    return max(0.0, hi - tolerance_m)


def penetration_m(part, insert) -> float:
    """Depth (m) of the overlap of two closed meshes (see :class:`Overlap`)."""
    return Overlap(part, insert).depth_m()


def candidate_directions(insert) -> np.ndarray:
    """(k, 3) unit directions to try: ± the insert's long principal axis, then ± the CAD axes."""
    v = np.asarray(insert.vertices) - insert.vertices.mean(axis=0)
    _, _, vt = np.linalg.svd(v, full_matrices=False)
    dirs = [vt[0], -vt[0]] + [s * e for e in np.eye(3) for s in (1.0, -1.0)]
    out = []
    for d in dirs:
        d = np.where(np.abs(d) < 1e-9, 0.0, d)
        d = d / np.linalg.norm(d)
        if all(np.dot(d, o) < 0.999 for o in out):
            out.append(d)
    return np.array(out)


def sweep_blocked_at(part, insert, direction, allow_m: float, n_steps: int = N_SWEEP_STEPS,
                     overlap: Overlap | None = None) -> float | None:
    """Travel (m) at which moving the insert along ``direction`` penetrates the part by more than ``allow_m``.

    None when it leaves the part's bounding box first (the direction is free).
    """
    d = np.asarray(direction, dtype=float)
    travel = float(np.max(part.vertices @ d) - np.min(insert.vertices @ d)) + 1e-3
    overlap = overlap or Overlap(part, insert, simplify_m=allow_m / 4)
    for s in np.linspace(0.0, travel, n_steps + 1)[1:]:
        if overlap.depth_m(d * s) > allow_m:
            return float(s)
    return None


def free_direction(part, insert, allow_m: float) -> tuple[np.ndarray | None, list[tuple[np.ndarray, float | None]]]:
    """(the direction the insert leaves along or None, [(direction, blocked travel or None)] tried).

    Of several free directions (a through hole), the one the insert sticks out
    toward (its centroid relative to the part's) wins.
    """
    overlap = Overlap(part, insert, simplify_m=allow_m / 4)
    tried = [(d, sweep_blocked_at(part, insert, d, allow_m, overlap=overlap)) for d in candidate_directions(insert)]
    free = [d for d, s in tried if s is None]
    if not free:
        return None, tried
    out_dir = insert.center_mass - part.center_mass
    return max(free, key=lambda d: float(np.dot(d, out_dir))), tried


def direction_from_text(text: str) -> np.ndarray:
    """``+z``, ``-x``, ``x`` or ``ax,ay,az`` -> (3,) unit vector; ValueError if it does not parse."""
    t = text.strip().lower().replace(" ", "")
    axes = {"x": 0, "y": 1, "z": 2}
    if t.lstrip("+-") in axes:
        v = np.zeros(3)
        v[axes[t.lstrip("+-")]] = -1.0 if t.startswith("-") else 1.0
        return v
    v = np.array([float(p) for p in t.split(",")])
    if v.shape != (3,) or not np.linalg.norm(v) > 0:
        raise ValueError(text)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class Frames:
    """Where the task frames sit in the cad frame, and the insert's length and assembled depth."""

    T_cad_part: np.ndarray  # (4, 4) part frame in the cad frame
    tip_z_m: float  # the insert's tip in the part frame when assembled (< 0: below the mouth)
    insert_length_m: float  # tip -> held end along +z

    @property
    def T_part_cad(self) -> np.ndarray:
        return np.linalg.inv(self.T_cad_part)


def task_frames(part, insert, axis) -> Frames:
    """The part frame on the insert's axis at the mouth (the part's top near the insert), +z = ``axis``."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    e = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = e - np.dot(e, z) * z
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z], axis=1)  # (3, 3) columns = part axes in cad
    c = np.asarray(insert.center_mass, dtype=float)
    vi = (np.asarray(insert.vertices) - c) @ R  # insert in axes through its centroid
    vp = (np.asarray(part.vertices) - c) @ R
    r_insert = float(np.max(np.linalg.norm(vi[:, :2], axis=1)))
    near = np.linalg.norm(vp[:, :2], axis=1) <= 1.5 * r_insert
    z_mouth = float(np.max(vp[near, 2])) if near.any() else float(np.max(vp[:, 2]))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = c + R @ np.array([0.0, 0.0, z_mouth])
    return Frames(T, float(np.min(vi[:, 2]) - z_mouth), float(np.ptp(vi[:, 2])))


def _ray_hits(segments_xy: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """(n_dirs, n_seg) distance along each ray from the origin to each segment (inf if it misses)."""
    a, b = segments_xy[:, 0], segments_xy[:, 1]  # (n_seg, 2)
    e = b - a
    u = dirs[:, None, :]  # (n_dirs, 1, 2)
    cross = lambda p, q: p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]
    denom = cross(u, e[None])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(a[None], e[None]) / denom
        s = cross(a[None], u) / denom
    ok = (np.abs(denom) > 1e-15) & (s >= 0) & (s <= 1) & (t > 0)
    return np.where(ok, t, np.inf)


def measure_clearance_m(part_pf, insert_pf, tip_z_m: float) -> float | None:
    """Diametral clearance (m) between the meshes in the part frame, or None if it cannot be measured.

    The meshes are cut by planes across the axis at several depths of the
    engaged length; along rays from the axis the gap to the part on one side
    plus the gap on the opposite side is the diametral clearance there; the
    smallest over rays and depths is the fit's clearance.
    """
    from trimesh.intersections import mesh_plane

    if not tip_z_m < 0:
        return None
    phi = np.linspace(0, 2 * np.pi, N_RAYS, endpoint=False)
    dirs = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    best = np.inf
    for f in SLICE_FRACTIONS:
        z = tip_z_m * (1 - f)
        origin, normal = [0.0, 0.0, z], [0.0, 0.0, 1.0]
        seg_i = mesh_plane(insert_pf, normal, origin)
        seg_p = mesh_plane(part_pf, normal, origin)
        if len(seg_i) == 0 or len(seg_p) == 0:
            continue
        hit_i = _ray_hits(seg_i[:, :, :2], dirs)
        r_insert = np.max(np.where(np.isfinite(hit_i), hit_i, -np.inf), axis=1)  # (n_rays,) outer boundary
        hit_p = _ray_hits(seg_p[:, :, :2], dirs)
        # The part's wall: its nearest boundary beyond half the insert's radius on that ray.
        hit_p = np.where(hit_p > 0.5 * r_insert[:, None], hit_p, np.inf)
        r_part = np.min(hit_p, axis=1)
        gap = r_part - r_insert  # (n_rays,)
        diam = gap + np.roll(gap, N_RAYS // 2)
        diam = diam[np.isfinite(diam)]
        if len(diam):
            best = min(best, float(np.min(diam)))
    return None if not np.isfinite(best) else best

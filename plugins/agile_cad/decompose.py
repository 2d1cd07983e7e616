"""Convex pieces of a non-convex part that keep its hole open, cached by mesh hash and settings.

MuJoCo collides every mesh geom as its convex hull, which fills a hole. The
part is cut with coacd; a piece whose hull still reaches into the channel the
insert sweeps on its way out (coacd bounds concavity relative to the whole
part, so a 0.2 mm fit needs finer pieces than it makes around a hole) is cut
again through the axis, its true shape taken as hull ∩ part, until the hull
stays out of the channel. MuJoCo then checks the result: the insert's hulls
moved along the axis from the assembled pose must not penetrate the part's
hulls deeper than the tolerance.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

MIN_HULL_VOLUME_M3 = 1e-13  # slivers below this (0.0001 mm^3) are dropped: MuJoCo refuses them
MIN_THICKNESS_M = 5e-6  # ... and pieces thinner than 5 µm (cut caps): MuJoCo's depth for them is unreliable
MAX_HULLS = 256


class Decomposition(BaseModel):
    """coacd settings (see coacd.run_coacd) and the refinement of pieces near the hole."""

    model_config = ConfigDict(extra="forbid")

    threshold: float = Field(default=0.05, gt=0, le=1, description="coacd concavity threshold (fraction of the part's size)")
    resolution: int = Field(default=1000, ge=100, description="coacd surface sampling resolution")
    mcts_iterations: int = Field(default=60, ge=10, description="coacd tree-search iterations per cut")
    mcts_max_depth: int = Field(default=2, ge=1)
    mcts_nodes: int = Field(default=10, ge=1)
    max_convex_hull: int = Field(default=-1, description="coacd's limit on the number of pieces (-1: none)")
    refine_depth: int = Field(default=10, ge=0, le=16, description="times a piece closing the hole may be cut in two")
    seed: int = 0


@dataclass
class Hulls:
    """Convex pieces, each (vertices (k, 3) m, faces (f, 3))."""

    pieces: list[tuple[np.ndarray, np.ndarray]]

    def save(self, path: Path) -> None:
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        arrays = {}
        for i, (v, f) in enumerate(self.pieces):
            arrays[f"v{i}"], arrays[f"f{i}"] = v, f
        np.savez(tmp, n=len(self.pieces), **arrays)
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> "Hulls":
        with np.load(path, allow_pickle=False) as z:
            return cls([(z[f"v{i}"], z[f"f{i}"]) for i in range(int(z["n"]))])


def cache_key(*arrays: np.ndarray, settings: dict) -> str:
    """sha256 of the meshes' bytes and the settings (JSON, sorted)."""
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(json.dumps(settings, sort_keys=True).encode())
    return h.hexdigest()[:24]


def _hull(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    import trimesh

    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            h = trimesh.Trimesh(vertices, process=False).convex_hull
            volume = h.volume
    except Exception:  # noqa: BLE001 - qhull refuses flat point sets: a sliver
        return None
    if not volume > MIN_HULL_VOLUME_M3:
        return None
    hv = np.asarray(h.vertices, dtype=float)
    centred = hv - hv.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]  # (3, 3) principal directions
    if np.min(np.ptp(centred @ axes.T, axis=0)) < MIN_THICKNESS_M:
        return None
    return hv, np.asarray(h.faces, dtype=np.int64)


def _manifold(v: np.ndarray, f: np.ndarray):
    import manifold3d

    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(v, dtype=np.float32),
                                               tri_verts=np.asarray(f, dtype=np.uint32)))


def _convex(v: np.ndarray):
    """A convex piece as a manifold, built from its points (a hull mesh in float32 may not be manifold)."""
    import manifold3d

    return manifold3d.Manifold.hull_points(np.asarray(v, dtype=np.float32))


def _vertices(m) -> np.ndarray:
    return np.asarray(m.to_mesh().vert_properties, dtype=float)[:, :3]


def simplified(vertices: np.ndarray, faces: np.ndarray, tol_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with vertices removed where its surface moves by less than ``tol_m`` (manifold), else as given."""
    m = _manifold(vertices, faces)
    if m.status().name != "NoError":
        return vertices, faces
    out = m.simplify(float(tol_m)).to_mesh()
    v, f = np.asarray(out.vert_properties, dtype=float)[:, :3], np.asarray(out.tri_verts, dtype=np.int64)
    return (v, f) if len(f) >= 4 else (vertices, faces)


def coacd_pieces(vertices: np.ndarray, faces: np.ndarray, s: Decomposition,
                 simplify_m: float = 0.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """coacd's convex hulls of a closed mesh (metres), cut from a copy simplified by ``simplify_m`` (faster).

    The pieces only seed the refinement, which measures against the full mesh.
    """
    import coacd

    if simplify_m > 0:
        vertices, faces = simplified(vertices, faces, simplify_m)

    coacd.set_log_level("error")
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64)),
        threshold=s.threshold, max_convex_hull=s.max_convex_hull, preprocess_mode="off",
        resolution=s.resolution, mcts_nodes=s.mcts_nodes, mcts_iterations=s.mcts_iterations,
        mcts_max_depth=s.mcts_max_depth, seed=s.seed,
    )
    out = []
    for v, _ in parts:
        h = _hull(np.asarray(v, dtype=float))
        if h is not None:
            out.append(h)
    return out


class Channel:
    """The way out of the insert: its hulls from the assembled pose (tip at ``tip_z_m``) up until the tip is at
    ``top_z_m``. ``depth(v)`` is how deep MuJoCo finds a convex piece with vertices ``v`` in the insert anywhere
    on that way (m), the measure every cut and merge is judged by."""

    N_POSES = 30

    def __init__(self, insert_hulls, tip_z_m: float, top_z_m: float, widen_m: float = 0.0):
        import manifold3d

        self.insert_hulls = [(np.asarray(v, dtype=float), f) for v, f in insert_hulls]
        if widen_m > 0:  # the channel as wide as the gap the pieces must leave free (hulled once, here)
            widened = [_hull(widened_across_axis(v, widen_m)) for v, _ in self.insert_hulls]
            self.insert_hulls = [h for h in widened if h is not None]
        self.z_offsets_m = np.linspace(0.0, top_z_m - tip_z_m, self.N_POSES)
        lifted = [manifold3d.Manifold.hull_points(np.vstack([v, v + [0.0, 0.0, top_z_m - tip_z_m]]).astype(np.float32))
                  for v, _ in self.insert_hulls]
        self.manifold = manifold3d.Manifold.batch_boolean(lifted, manifold3d.OpType.Add) if len(lifted) > 1 else lifted[0]
        bb = self.manifold.bounding_box()
        self.lo, self.hi = np.array(bb[:3]), np.array(bb[3:])

    def misses(self, v: np.ndarray) -> bool:
        return bool(np.any(v.min(axis=0) > self.hi) or np.any(v.max(axis=0) < self.lo))

    def depth(self, v: np.ndarray) -> float:
        if self.misses(v) or not (_convex(v) ^ self.manifold).volume() > 0:  # no overlap: MuJoCo not needed
            return 0.0
        return float(per_hull_penetration_m([(v, None)], self.insert_hulls, self.z_offsets_m)[0])


def widened_across_axis(v: np.ndarray, r_m: float, n_dirs: int = 16) -> np.ndarray:
    """(n_dirs · k, 3) points whose hull is the convex piece ``v`` (k, 3) widened by ``r_m`` across the z axis.

    The hull of ``v + r u`` over ``n_dirs`` unit vectors ``u`` in the xy plane: the Minkowski sum with a
    polygon inscribed in the disk of radius ``r_m`` (within ``r_m (1 − cos(π / n_dirs))``: 2 % at 16).
    """
    phi = np.arange(n_dirs) * (2.0 * np.pi / n_dirs)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(n_dirs)], axis=1) * r_m  # (n_dirs, 3)
    return (np.asarray(v, dtype=float)[None, :, :] + u[:, None, :]).reshape(-1, 3)


def channel(insert_hulls, tip_z_m: float, top_z_m: float, widen_m: float = 0.0) -> Channel:
    """The :class:`Channel` of insert hulls given in the part frame at the assembled pose.

    ``widen_m`` > 0 widens it across the axis: pieces kept out of it leave that much of the fit's gap free,
    where a convex piece of a round bore would otherwise fill the gap with its chord.
    """
    return Channel(insert_hulls, tip_z_m, top_z_m, widen_m)


def _cut_planes(c: np.ndarray, z_cuts: tuple[float, ...]) -> list[tuple[np.ndarray, float]]:
    """Candidate (normal, offset) cuts of a piece with centre ``c``: through the axis (radial, x, y) and across it."""
    planes = [(np.array([1.0, 0.0, 0.0]), 0.0), (np.array([0.0, 1.0, 0.0]), 0.0)]
    radial = np.array([c[0], c[1], 0.0])
    if np.linalg.norm(radial) > 1e-9:  # halves the arc of the hole this piece covers
        planes.insert(0, (np.cross([0.0, 0.0, 1.0], radial / np.linalg.norm(radial)), 0.0))
    planes += [(np.array([0.0, 0.0, 1.0]), float(z)) for z in z_cuts]
    planes.append((np.array([0.0, 0.0, 1.0]), float(c[2])))
    return planes



def refine(part_v: np.ndarray, part_f: np.ndarray, pieces, channel_m, tol_m: float, max_depth: int,
           z_cuts: tuple[float, ...] = ()):
    """Pieces whose hull intrudes into the channel by more than ``tol_m`` cut in two, recursively.

    Each cut is the one of a few planes (through the z axis, or across it at
    ``z_cuts`` and the piece's centre) that leaves the least intrusion.
    Returns (pieces, number of cuts, worst intrusion left in m).
    """
    part_m = _manifold(part_v, part_f)
    if part_m.status().name != "NoError":
        raise ValueError(f"the part mesh is not a manifold solid for the refinement ({part_m.status().name})")
    queue = [(v, f, 0, channel_m.depth(v)) for v, f in pieces]
    out, cuts, worst = [], 0, 0.0
    while queue:
        queue.sort(key=lambda q: q[3])
        v, f, depth, intrusion = queue.pop()  # the worst first, so the hull budget goes where it matters
        if intrusion <= tol_m or depth >= max_depth or len(out) + len(queue) + 2 > MAX_HULLS:
            out.append((v, f))
            worst = max(worst, intrusion)
            continue
        piece = _convex(v) ^ part_m  # the part's material this hull stands for
        if piece.num_vert() < 4:
            continue  # the hull covers no material (outside the part): drop it
        c = _vertices(piece).mean(axis=0)
        best = None
        for n, offset in _cut_planes(c, z_cuts):
            halves = []
            for half in piece.split_by_plane(n.tolist(), offset):
                h = _hull(_vertices(half)) if half.num_vert() >= 4 else None
                if h is not None:
                    halves.append((*h, depth + 1, channel_m.depth(h[0])))
            if len(halves) < 2:
                continue
            score = max(q[3] for q in halves)
            if best is None or score < best[0]:
                best = (score, halves)
        if best is None:
            out.append((v, f))
            worst = max(worst, intrusion)
            continue
        cuts += 1
        queue += best[1]
    return out, cuts, worst


def merge(pieces, channel_m, tol_m: float):
    """Greedily replace two touching hulls by the hull of both while that stays out of the channel (fewer geoms).

    A merged hull whose box misses the channel's box needs no boolean test.
    """
    hulls = [np.asarray(v, dtype=float) for v, _ in pieces]
    changed = True
    while changed and len(hulls) > 1:
        changed = False
        a = 0
        while a < len(hulls):
            b = a + 1
            while b < len(hulls):
                lo_a, hi_a = hulls[a].min(axis=0), hulls[a].max(axis=0)
                lo_b, hi_b = hulls[b].min(axis=0), hulls[b].max(axis=0)
                gap = 1e-3 * float(np.max(np.maximum(hi_a, hi_b) - np.minimum(lo_a, lo_b)))
                if np.any(lo_b > hi_a + gap) or np.any(hi_b < lo_a - gap):
                    b += 1
                    continue
                both = np.vstack([hulls[a], hulls[b]])
                clear = channel_m.misses(both) or channel_m.depth(both) <= tol_m
                h = _hull(both) if clear else None
                if h is None:
                    b += 1
                    continue
                hulls[a] = h[0]
                del hulls[b]
                changed = True
            a += 1
    out = []
    for v in hulls:
        h = _hull(v)
        if h is not None:
            out.append(h)
    return out


def per_hull_penetration_m(part_hulls, insert_hulls, z_offsets_m) -> np.ndarray:
    """(n_part_hulls,) deepest penetration (m, >= 0) MuJoCo reports for each part hull against the insert's
    hulls moved up by each z offset."""
    import mujoco

    spec = mujoco.MjSpec()
    part = spec.worldbody.add_body(name="part")
    obj = spec.worldbody.add_body(name="object")
    obj.add_freejoint()
    for body, hulls, tag in ((part, part_hulls, "p"), (obj, insert_hulls, "i")):
        for i, (v, f) in enumerate(hulls):
            kw = {} if f is None else {"userface": np.asarray(f).ravel().tolist()}
            spec.add_mesh(name=f"{tag}{i}", uservert=np.asarray(v).ravel().tolist(), **kw)
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{tag}{i}", contype=1 if tag == "i" else 2,
                          conaffinity=2 if tag == "i" else 1)
    model = spec.compile()
    data = mujoco.MjData(model)
    part_id = model.body("part").id
    hull_of_geom = np.full(model.ngeom, -1)
    part_geoms = np.flatnonzero(model.geom_bodyid == part_id)
    hull_of_geom[part_geoms] = np.arange(len(part_geoms))
    worst = np.zeros(len(part_hulls))
    for dz in z_offsets_m:
        data.qpos[:7] = [0.0, 0.0, dz, 1.0, 0.0, 0.0, 0.0]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        n = data.ncon
        if n:
            h = hull_of_geom[data.contact.geom[:n]].max(axis=1)  # (n,) the part hull of each contact, or -1
            hit = h >= 0
            np.maximum.at(worst, h[hit], -data.contact.dist[:n][hit])
    return worst


def max_penetration_m(part_hulls, insert_hulls, z_offsets_m: np.ndarray) -> float:
    """Deepest penetration (m, >= 0) MuJoCo reports between the insert's hulls moved up by each z offset and the part's."""
    return float(per_hull_penetration_m(part_hulls, insert_hulls, z_offsets_m).max(initial=0.0))

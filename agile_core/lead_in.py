"""The lead-in chamfer on the object's tip: one figure and one shape for the physics scene and the model.

Real pegs, screws and plugs have a chamfer on their tip edge, so a lateral error up to about its size is
guided into the fit instead of landing the tip on the rim. The physics check simulates that chamfer
(``agile_physics.scene``); the deviation model's ledge probe (:mod:`agile_core.free_region`) collides the same
shape, so what the model calls a ledge is what the physics catches on.
"""

from __future__ import annotations

import numpy as np

LEAD_IN_CHAMFER_M = 1e-3  # 45° on the object's tip edge: errors up to ~1 mm are guided into the fit


def chamfered_vertices(g: dict, chamfer_m: float = LEAD_IN_CHAMFER_M) -> np.ndarray | None:
    """Vertices (k, 3) of the convex hull of a tip geom with a 45° chamfer on its bottom edge, or None.

    Only an axis-aligned cylinder or box whose bottom face lies on the object tip plane (z = 0) is
    chamfered; anything else keeps its primitive.
    """
    if chamfer_m <= 0 or g["type"] not in ("cylinder", "box"):
        return None
    if not np.allclose(g.get("quat_wxyz", [1, 0, 0, 0]), [1, 0, 0, 0], atol=1e-9):
        return None
    pos = np.asarray(g.get("pos_m", [0, 0, 0]), dtype=float)
    half_z = g["size_m"][1] if g["type"] == "cylinder" else g["size_m"][2]
    if abs(pos[2] - half_z) > 1e-9:
        return None
    c = min(chamfer_m, 0.5 * half_z)
    if g["type"] == "cylinder":
        r = g["size_m"][0]
        c = min(c, 0.5 * r)
        phi = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        ring = lambda radius, z: np.stack([radius * np.cos(phi), radius * np.sin(phi), np.full_like(phi, z)], 1)
        rings = [ring(r - c, 0.0), ring(r, c), ring(r, 2 * half_z)]
    else:
        hx, hy = g["size_m"][0], g["size_m"][1]
        c = min(c, 0.5 * hx, 0.5 * hy)
        rect = lambda ax, ay, z: np.array([[sx * ax, sy * ay, z] for sx in (-1, 1) for sy in (-1, 1)])
        rings = [rect(hx - c, hy - c, 0.0), rect(hx, hy, c), rect(hx, hy, 2 * half_z)]
    return np.vstack(rings) + [pos[0], pos[1], 0.0]


def with_lead_in(geoms: list[dict], chamfer_m: float = LEAD_IN_CHAMFER_M) -> list[dict]:
    """The task's geoms with every object tip geom replaced by its chamfered hull (a mesh of inline vertices)."""
    out = []
    for i, g in enumerate(geoms):
        verts = chamfered_vertices(g, chamfer_m) if g["body"] == "object" else None
        out.append(g if verts is None else {"name": f"{g.get('name', i)}_chamfered", "body": "object",
                                             "type": "mesh", "vertices_m": verts})
    return out

"""MuJoCo primitives the built-in task kinds are made of (pure, no I/O).

Frames (shared convention): the part frame has its origin at the centre of
the hole/port mouth on the part's top face, +z out of the part; the object
frame has its origin at the object's tip, +z along the object away from the
tip. Every geom is ``{"name", "body", "type", "size_m", "pos_m", "quat_wxyz"}``
in its body frame with MuJoCo size semantics (box: half sizes; cylinder:
radius, half length).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


MM = 1e-3

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class StrictGeometry(BaseModel):
    """Base of the built-in kinds' ``geometry:`` models: a typo or a NaN is an error, not a default."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
_IDENTITY = [1.0, 0.0, 0.0, 0.0]


def box(name, body, half_m, pos_m, yaw_rad=0.0) -> dict:
    quat = [float(np.cos(yaw_rad / 2)), 0.0, 0.0, float(np.sin(yaw_rad / 2))]
    return {"name": name, "body": body, "type": "box", "size_m": [float(v) for v in half_m],
            "pos_m": [float(v) for v in pos_m], "quat_wxyz": quat}


def cylinder(name, body, radius_m, half_len_m, pos_m) -> dict:
    return {"name": name, "body": body, "type": "cylinder", "size_m": [float(radius_m), float(half_len_m)],
            "pos_m": [float(v) for v in pos_m], "quat_wxyz": list(_IDENTITY)}


def ring_of_boxes(prefix: str, inner_radius_m: float, outer_radius_m: float, z_top_m: float, z_bottom_m: float,
                  segments: int) -> list[dict]:
    """A round bore as a regular polygon of boxes whose inner faces are tangent to ``inner_radius_m``.

    Box i occupies ``inner <= n_i·x <= outer`` (n_i its radial direction), so
    no box ever reaches into the polygon's interior however wide it is; the
    width is chosen so neighbours overlap and the wall has no gaps.
    """
    half_radial = (outer_radius_m - inner_radius_m) / 2
    half_tangential = outer_radius_m * np.tan(np.pi / segments) * 1.05
    half_z = (z_top_m - z_bottom_m) / 2
    z_mid = (z_top_m + z_bottom_m) / 2
    out = []
    for i in range(segments):
        phi = 2 * np.pi * i / segments
        r = inner_radius_m + half_radial
        out.append(box(f"{prefix}{i}", "part", [half_radial, half_tangential, half_z],
                        [r * np.cos(phi), r * np.sin(phi), z_mid], phi))
    return out

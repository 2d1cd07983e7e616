"""A reference peg-in-hole of known clearance, in the task geometry format.

Used by the tests and the stiffness check independently of the shipped tasks:
a round peg (tip at the object-frame origin, axis +z) and a square hole of
half-width ``radius + clearance`` cut into a plate whose top face is the part
frame's z = 0, built from four wall boxes and a floor at ``-depth``.
"""

from __future__ import annotations

import numpy as np


def peg_hole_geoms(
    radius_m: float = 0.005,
    clearance_m: float = 0.0002,
    depth_m: float = 0.015,
    length_m: float = 0.04,
    plate_half_m: float = 0.03,
) -> list[dict]:
    """Geoms (task API format) of the reference peg and hole."""
    a = radius_m + clearance_m  # hole half-width
    w = (plate_half_m - a) / 2.0  # wall half-thickness
    h = depth_m / 2.0
    geoms = [
        {"name": "peg", "body": "object", "type": "cylinder", "size_m": [radius_m, length_m / 2],
         "pos_m": [0, 0, length_m / 2], "quat_wxyz": [1, 0, 0, 0]},
        {"name": "floor", "body": "part", "type": "box", "size_m": [plate_half_m, plate_half_m, 0.005],
         "pos_m": [0, 0, -depth_m - 0.005], "quat_wxyz": [1, 0, 0, 0]},
    ]
    for i, (sx, sy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        if sx:
            size, pos = [w, plate_half_m, h], [sx * (a + w), 0, -h]
        else:
            size, pos = [a, w, h], [0, sy * (a + w), -h]
        geoms.append({"name": f"wall{i}", "body": "part", "type": "box", "size_m": size, "pos_m": pos,
                      "quat_wxyz": [1, 0, 0, 0]})
    return geoms


def straight_insertion(depth_m: float = 0.015, approach_m: float = 0.02, n: int = 36) -> np.ndarray:
    """(n, 4, 4) object poses in the part frame: from ``approach_m`` above the mouth down to the floor."""
    z = np.linspace(approach_m, -depth_m, n)
    T = np.repeat(np.eye(4)[None], n, axis=0)
    T[:, 2, 3] = z
    return T

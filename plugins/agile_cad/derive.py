"""Defaults of a CAD task from its geometry: goal cloud above the part, step sizes from the clearance (pure).

Calibrated so that the shipped peg-in-hole (Ø10 mm, 20 mm deep, 0.2 mm
clearance) gets back the values in its task.yaml: goal cloud centred 40 mm
above the mouth, ±15 × ±15 × ±8 mm, 3 mm steps, 2 mm goal tolerance.
"""

from __future__ import annotations

import math

import numpy as np

DEFAULT_COLLISION_TOLERANCE_MM = 0.02  # the shipped tasks' value


def _round(x: float, digits: int = 3) -> float:
    return float(f"{x:.{digits}g}")


def goal_cloud_mm(depth_mm: float, part_top_mm: float) -> dict:
    """Centre and half extents of the goal cloud: above the part's highest point, sized by the insertion depth."""
    d = max(depth_mm, 1.0)
    half_xy = float(np.clip(0.75 * d, 5.0, 30.0))
    half_z = float(np.clip(0.4 * d, 2.0, 15.0))
    centre_z = max(part_top_mm, 0.0) + max(d + 20.0, half_z + 5.0)
    return {"center_mm": [0.0, 0.0, _round(centre_z, 4)], "half_extent_mm": [_round(half_xy), _round(half_xy), _round(half_z)]}


def env_settings(clearance_mm: float, depth_mm: float, goal: dict, insert_length_mm: float,
                 part_radius_mm: float, penetration_mm: float) -> dict:
    """Step bound, tolerances and episode length of the kinematic environment.

    A step is 15 clearances (3 mm for a 0.2 mm fit), at most a quarter of the
    insertion depth and at least 0.5 mm; the collision tolerance covers the
    deepest penetration the decomposition leaves along the way out (× 1.5).
    """
    step = float(np.clip(15.0 * clearance_mm, 0.5, 3.0))
    step = min(step, max(0.25 * depth_mm, 0.1))
    travel = depth_mm + goal["center_mm"][2] + max(goal["half_extent_mm"])
    top = goal["center_mm"][2] + goal["half_extent_mm"][2] + insert_length_mm
    reach = max(goal["half_extent_mm"][:2]) + part_radius_mm
    return {
        "max_step_mm": _round(step),
        "max_steps": int(max(100, math.ceil(4 * travel / step))),
        "collision_tolerance_mm": _round(max(DEFAULT_COLLISION_TOLERANCE_MM, 1.5 * penetration_mm)),
        "goal_tolerance_mm": _round(float(np.clip(2.0 * step / 3.0, 0.1, 2.0))),
        "distance_unit_mm": 10.0,
        "workspace_half_extent_mm": [_round(max(100.0, reach)), _round(max(100.0, reach)), _round(max(120.0, top), 4)],
    }

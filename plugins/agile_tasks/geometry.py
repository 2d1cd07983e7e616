"""Task geometry from the dimensions in task.yaml, as MuJoCo primitives (pure, no I/O).

Frames (shared convention): the part frame has its origin at the centre of
the hole/port mouth on the part's top face, +z out of the part; the object
frame has its origin at the object's tip, +z along the object away from the
tip. Every geom is ``{"name", "body", "type", "size_m", "pos_m", "quat_wxyz"}``
in its body frame with MuJoCo size semantics (box: half sizes; cylinder:
radius, half length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agile_core.task_spec import ConnectorGeometry, PegInHoleGeometry, ScrewGeometry

MM = 1e-3
_IDENTITY = [1.0, 0.0, 0.0, 0.0]


@dataclass(frozen=True)
class TaskGeometry:
    geoms: list[dict]
    assembled_pos_m: np.ndarray  # (3,) object tip in the part frame, assembled
    object_length_m: float  # tip -> held end
    clearance_m: float  # diametral clearance of the fit
    thread_pitch_m: float | None = None  # screwing only
    thread_tolerance_m: float = 0.0
    unscrew_sign: float = 1.0  # sign of the z rotation that unscrews (+1 right-hand, -1 left-hand)


def _box(name, body, half_m, pos_m, yaw_rad=0.0) -> dict:
    quat = [float(np.cos(yaw_rad / 2)), 0.0, 0.0, float(np.sin(yaw_rad / 2))]
    return {"name": name, "body": body, "type": "box", "size_m": [float(v) for v in half_m],
            "pos_m": [float(v) for v in pos_m], "quat_wxyz": quat}


def _cylinder(name, body, radius_m, half_len_m, pos_m) -> dict:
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
        out.append(_box(f"{prefix}{i}", "part", [half_radial, half_tangential, half_z],
                        [r * np.cos(phi), r * np.sin(phi), z_mid], phi))
    return out


def peg_in_hole(g: PegInHoleGeometry) -> TaskGeometry:
    r_peg = g.peg_diameter_mm / 2 * MM
    r_hole = r_peg + g.clearance_mm / 2 * MM
    depth = g.hole_depth_mm * MM
    outer = g.block_half_width_mm * MM
    length = g.peg_length_mm * MM
    geoms = ring_of_boxes("wall", r_hole, outer, 0.0, -depth, g.wall_segments)
    geoms.append(_box("bottom", "part", [outer, outer, 2.5 * MM], [0.0, 0.0, -depth - 2.5 * MM]))
    geoms.append(_cylinder("peg", "object", r_peg, length / 2, [0.0, 0.0, length / 2]))
    return TaskGeometry(geoms, np.array([0.0, 0.0, -depth]), length, g.clearance_mm * MM)


def screwing(g: ScrewGeometry) -> TaskGeometry:
    r_shank = g.thread_diameter_mm / 2 * MM
    r_bore = r_shank + g.clearance_mm / 2 * MM
    engaged = g.thread_length_mm * MM
    outer = g.block_half_width_mm * MM
    # The tapped hole is 2 mm deeper than the screw so the tip never bottoms out.
    depth = engaged + 2 * MM
    geoms = ring_of_boxes("bore", r_bore, outer, 0.0, -depth, g.wall_segments)
    geoms.append(_box("bottom", "part", [outer, outer, 2.5 * MM], [0.0, 0.0, -depth - 2.5 * MM]))
    head_h = g.head_height_mm * MM
    geoms.append(_cylinder("shank", "object", r_shank, engaged / 2, [0.0, 0.0, engaged / 2]))
    geoms.append(_cylinder("head", "object", g.head_diameter_mm / 2 * MM, head_h / 2, [0.0, 0.0, engaged + head_h / 2]))
    return TaskGeometry(
        geoms,
        np.array([0.0, 0.0, -engaged]),
        engaged + head_h,
        g.clearance_mm * MM,
        thread_pitch_m=g.pitch_mm * MM,
        thread_tolerance_m=g.thread_tolerance_mm * MM,
        unscrew_sign=1.0 if g.right_handed else -1.0,
    )


def connector(g: ConnectorGeometry) -> TaskGeometry:
    """Plug with a latch hook on +x; socket with a lip over the hook and release play on -x."""
    px, py, pz = (v / 2 * MM for v in g.plug_size_mm)  # half sizes; pz = half length
    c = g.clearance_mm / 2 * MM  # per side
    depth = g.socket_depth_mm * MM
    hook = g.hook_protrusion_mm * MM
    hook_h = g.hook_height_mm * MM
    lip_h = g.lip_height_mm * MM
    wall = g.wall_mm * MM
    play = g.release_play_mm * MM
    # Socket cavity (part frame, z from -depth to 0).
    x_min = -(px + c + play)
    x_lip = px + c  # lip's inner face: the plug body just passes it
    x_max = px + c + hook + c  # pocket behind the lip that holds the hook
    y_half = py + c
    hook_top_z = -lip_h - g.hook_top_gap_mm * MM  # assembled
    geoms = [
        _box("wall_minus_x", "part", [wall / 2, y_half + wall, depth / 2], [x_min - wall / 2, 0.0, -depth / 2]),
        _box("wall_plus_x", "part", [wall / 2, y_half + wall, depth / 2], [x_max + wall / 2, 0.0, -depth / 2]),
        _box("wall_minus_y", "part", [(x_max - x_min) / 2 + wall, wall / 2, depth / 2],
             [(x_max + x_min) / 2, -y_half - wall / 2, -depth / 2]),
        _box("wall_plus_y", "part", [(x_max - x_min) / 2 + wall, wall / 2, depth / 2],
             [(x_max + x_min) / 2, y_half + wall / 2, -depth / 2]),
        _box("lip", "part", [(x_max - x_lip) / 2, y_half, lip_h / 2], [(x_max + x_lip) / 2, 0.0, -lip_h / 2]),
        _box("bottom", "part", [(x_max - x_min) / 2 + wall, y_half + wall, 1.5 * MM],
             [(x_max + x_min) / 2, 0.0, -depth - 1.5 * MM]),
        _box("plug", "object", [px, py, pz], [0.0, 0.0, pz]),
        # Hook, in the object frame: assembled tip is at z = -depth.
        _box("hook", "object", [hook / 2, 0.6 * py, hook_h / 2],
             [px + hook / 2, 0.0, depth + hook_top_z - hook_h / 2]),
    ]
    return TaskGeometry(geoms, np.array([0.0, 0.0, -depth]), 2 * pz, g.clearance_mm * MM)


BUILDERS = {"peg_in_hole": peg_in_hole, "screwing": screwing, "connector_insertion": connector}


def build(geometry) -> TaskGeometry:
    """TaskGeometry for any geometry model of task.yaml."""
    return BUILDERS[geometry.kind](geometry)

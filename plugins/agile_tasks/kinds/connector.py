"""Task kind ``connector_insertion``: a latching plug whose extraction path bends."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from agile_core.interfaces import TaskGeometry
from agile_tasks.primitives import MM, box, StrictGeometry, Vec3


class ConnectorGeometry(StrictGeometry):
    """A rectangular plug with a latch hook that snaps under a lip of the socket.

    The socket is wider than the plug on the side opposite the lip (the latch
    release play), so the plug must first move sideways to free the hook and
    only then straight out: the extraction path bends.
    """

    kind: Literal["connector_insertion"]
    plug_size_mm: Vec3 = Field(description="plug body [x, y, z] (z = length along the insertion axis)")
    clearance_mm: float = Field(gt=0, description="diametral clearance of the plug in the socket (per axis)")
    socket_depth_mm: float = Field(gt=0)
    hook_protrusion_mm: float = Field(gt=0, description="how far the latch hook sticks out of the plug's +x face")
    hook_height_mm: float = Field(gt=0)
    hook_top_gap_mm: float = Field(gt=0, description="assembled: vertical gap between hook top and lip underside")
    lip_height_mm: float = Field(gt=0, description="thickness of the socket lip along the insertion axis")
    release_play_mm: float = Field(gt=0, description="extra socket width on the -x side for unlatching")
    wall_mm: float = Field(gt=0, description="socket wall thickness")

    @model_validator(mode="after")
    def _fits(self):
        if self.release_play_mm <= self.hook_protrusion_mm + self.clearance_mm:
            raise ValueError("release_play_mm must exceed hook_protrusion_mm + clearance_mm, or the latch never frees")
        if self.lip_height_mm + self.hook_top_gap_mm + self.hook_height_mm >= self.socket_depth_mm:
            raise ValueError("lip, gap and hook must fit within socket_depth_mm")
        if self.plug_size_mm[2] <= self.socket_depth_mm:
            raise ValueError("plug_size_mm[2] must exceed socket_depth_mm so the plug can be held")
        return self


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
        box("wall_minus_x", "part", [wall / 2, y_half + wall, depth / 2], [x_min - wall / 2, 0.0, -depth / 2]),
        box("wall_plus_x", "part", [wall / 2, y_half + wall, depth / 2], [x_max + wall / 2, 0.0, -depth / 2]),
        box("wall_minus_y", "part", [(x_max - x_min) / 2 + wall, wall / 2, depth / 2],
             [(x_max + x_min) / 2, -y_half - wall / 2, -depth / 2]),
        box("wall_plus_y", "part", [(x_max - x_min) / 2 + wall, wall / 2, depth / 2],
             [(x_max + x_min) / 2, y_half + wall / 2, -depth / 2]),
        box("lip", "part", [(x_max - x_lip) / 2, y_half, lip_h / 2], [(x_max + x_lip) / 2, 0.0, -lip_h / 2]),
        box("bottom", "part", [(x_max - x_min) / 2 + wall, y_half + wall, 1.5 * MM],
             [(x_max + x_min) / 2, 0.0, -depth - 1.5 * MM]),
        box("plug", "object", [px, py, pz], [0.0, 0.0, pz]),
        # Hook, in the object frame: assembled tip is at z = -depth.
        box("hook", "object", [hook / 2, 0.6 * py, hook_h / 2],
             [px + hook / 2, 0.0, depth + hook_top_z - hook_h / 2]),
    ]
    return TaskGeometry(geoms, np.array([0.0, 0.0, -depth]), 2 * pz, g.clearance_mm * MM)


class Kind:
    """The ``connector_insertion`` task kind."""

    name = "connector_insertion"
    geometry_model = ConnectorGeometry

    def build(self, geometry: ConnectorGeometry, data_dir: Path) -> TaskGeometry:
        return connector(geometry)

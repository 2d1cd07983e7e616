"""Task kind ``peg_in_hole``: a cylindrical peg in a blind round hole."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from agile_core.interfaces import TaskGeometry
from agile_tasks.primitives import MM, box, cylinder, ring_of_boxes, StrictGeometry


class PegInHoleGeometry(StrictGeometry):
    """A cylindrical peg in a blind hole; the hole wall is a ring of boxes."""

    kind: Literal["peg_in_hole"]
    peg_diameter_mm: float = Field(gt=0, description="peg diameter")
    peg_length_mm: float = Field(gt=0, description="peg length, tip to held end")
    clearance_mm: float = Field(gt=0, description="diametral clearance (hole diameter - peg diameter)")
    hole_depth_mm: float = Field(gt=0, description="depth of the blind hole")
    block_half_width_mm: float = Field(gt=0, description="half width of the receiving block (outer wall radius)")
    wall_segments: int = Field(default=12, ge=6, le=64, description="boxes in the ring that forms the hole wall")

    @model_validator(mode="after")
    def _fits(self):
        if self.block_half_width_mm <= self.peg_diameter_mm / 2 + self.clearance_mm:
            raise ValueError("block_half_width_mm must exceed the hole radius")
        if self.peg_length_mm <= self.hole_depth_mm:
            raise ValueError("peg_length_mm must exceed hole_depth_mm so the peg can be held")
        return self


def peg_in_hole(g: PegInHoleGeometry) -> TaskGeometry:
    r_peg = g.peg_diameter_mm / 2 * MM
    r_hole = r_peg + g.clearance_mm / 2 * MM
    depth = g.hole_depth_mm * MM
    outer = g.block_half_width_mm * MM
    length = g.peg_length_mm * MM
    geoms = ring_of_boxes("wall", r_hole, outer, 0.0, -depth, g.wall_segments)
    geoms.append(box("bottom", "part", [outer, outer, 2.5 * MM], [0.0, 0.0, -depth - 2.5 * MM]))
    geoms.append(cylinder("peg", "object", r_peg, length / 2, [0.0, 0.0, length / 2]))
    return TaskGeometry(geoms, np.array([0.0, 0.0, -depth]), length, g.clearance_mm * MM)


class Kind:
    """The ``peg_in_hole`` task kind."""

    name = "peg_in_hole"
    geometry_model = PegInHoleGeometry

    def build(self, geometry: PegInHoleGeometry, data_dir: Path) -> TaskGeometry:
        return peg_in_hole(geometry)

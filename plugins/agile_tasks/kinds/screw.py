"""Task kind ``screwing``: a cap screw in a tapped hole, rotation coupled to translation by the pitch."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from agile_core.interfaces import TaskGeometry
from agile_tasks.primitives import MM, box, cylinder, ring_of_boxes, StrictGeometry


class ScrewGeometry(StrictGeometry):
    """A cap screw in a tapped hole: rotation about the axis is coupled to translation by the pitch."""

    kind: Literal["screwing"]
    thread_diameter_mm: float = Field(gt=0, description="nominal (major) thread diameter, e.g. 8 for M8")
    pitch_mm: float = Field(gt=0, description="thread pitch: axial advance per turn")
    thread_length_mm: float = Field(gt=0, description="threaded shank length under the head = engaged length")
    clearance_mm: float = Field(gt=0, description="diametral clearance of the shank in the bore")
    head_diameter_mm: float = Field(gt=0)
    head_height_mm: float = Field(gt=0)
    block_half_width_mm: float = Field(gt=0)
    wall_segments: int = Field(default=12, ge=6, le=64)
    thread_tolerance_mm: float = Field(
        default=0.1, gt=0, description="axial displacement off the helix tolerated while the thread is engaged"
    )
    right_handed: bool = Field(default=True, description="right-hand thread: unscrewing turns about +z (counter-clockwise seen from above)")

    @model_validator(mode="after")
    def _fits(self):
        if self.head_diameter_mm <= self.thread_diameter_mm + self.clearance_mm:
            raise ValueError("head_diameter_mm must exceed the bore diameter, or the head falls through")
        if self.block_half_width_mm <= self.head_diameter_mm / 2:
            raise ValueError("block_half_width_mm must exceed the head radius")
        return self


def screwing(g: ScrewGeometry) -> TaskGeometry:
    r_shank = g.thread_diameter_mm / 2 * MM
    r_bore = r_shank + g.clearance_mm / 2 * MM
    engaged = g.thread_length_mm * MM
    outer = g.block_half_width_mm * MM
    # The tapped hole is 2 mm deeper than the screw so the tip never bottoms out.
    depth = engaged + 2 * MM
    geoms = ring_of_boxes("bore", r_bore, outer, 0.0, -depth, g.wall_segments)
    geoms.append(box("bottom", "part", [outer, outer, 2.5 * MM], [0.0, 0.0, -depth - 2.5 * MM]))
    head_h = g.head_height_mm * MM
    geoms.append(cylinder("shank", "object", r_shank, engaged / 2, [0.0, 0.0, engaged / 2]))
    geoms.append(cylinder("head", "object", g.head_diameter_mm / 2 * MM, head_h / 2, [0.0, 0.0, engaged + head_h / 2]))
    return TaskGeometry(
        geoms,
        np.array([0.0, 0.0, -engaged]),
        engaged + head_h,
        g.clearance_mm * MM,
        thread_pitch_m=g.pitch_mm * MM,
        thread_tolerance_m=g.thread_tolerance_mm * MM,
        unscrew_sign=1.0 if g.right_handed else -1.0,
    )


class Kind:
    """The ``screwing`` task kind."""

    name = "screwing"
    geometry_model = ScrewGeometry

    def build(self, geometry: ScrewGeometry, data_dir: Path) -> TaskGeometry:
        return screwing(geometry)

"""Pydantic models for the files users write (robot YAML).

Every model forbids unknown fields so that a typo is an error, not a default.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from agile_core.geometry import pose_to_matrix

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class Pose(BaseModel):
    """A rigid transform: translation in metres, roll-pitch-yaw in degrees (R = Rz·Ry·Rx)."""

    model_config = ConfigDict(extra="forbid")

    pos_m: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="translation [x, y, z] in metres")
    rpy_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="roll, pitch, yaw in degrees")

    def matrix(self) -> np.ndarray:
        """(4, 4) homogeneous transform."""
        return pose_to_matrix(self.pos_m, self.rpy_deg)


class RobotSpec(BaseModel):
    """One robot of the cell, as written in ``robots/<name>.yaml``."""

    model_config = ConfigDict(extra="forbid", title="agile robot")

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_\-]*$", description="unique robot name in the cell")
    model: str = Field(
        pattern=r"^[A-Za-z0-9_\-]+:[A-Za-z0-9_\-]+$",
        description="'<robot-model plugin>:<model name>', e.g. robosuite:Panda (see `agile plugins list`)",
    )
    stiffness_n_per_m: float = Field(gt=0, description="translational (controlled) stiffness in N/m")
    repeatability_mm: float = Field(ge=0, description="pose repeatability ± in mm (ISO 9283)")
    base: Pose = Field(default_factory=Pose, description="robot base in the cell frame")
    tool: Pose = Field(default_factory=Pose, description="flange -> tool centre point")
    description: str = Field(default="", description="free text shown in listings")

    @property
    def family(self) -> str:
        return self.model.split(":", 1)[0]

    @property
    def model_name(self) -> str:
        return self.model.split(":", 1)[1]

"""Pydantic models for the files users write (robot YAML).

Every model forbids unknown fields so that a typo is an error, not a default.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from agile_core.geometry import pose_to_matrix

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class Pose(BaseModel):
    """A rigid transform: translation in metres, roll-pitch-yaw in degrees (R = Rz·Ry·Rx)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    pos_m: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="translation [x, y, z] in metres")
    rpy_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="roll, pitch, yaw in degrees")

    def matrix(self) -> np.ndarray:
        """(4, 4) homogeneous transform."""
        return pose_to_matrix(self.pos_m, self.rpy_deg)


class RobotSpec(BaseModel):
    """One robot of the cell, as written in ``robots/<name>.yaml``."""

    model_config = ConfigDict(extra="forbid", title="agile robot", allow_inf_nan=False)

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_\-]*$", max_length=64, description="unique robot name in the cell")
    model: str = Field(
        pattern=r"^[A-Za-z0-9_\-]+:[A-Za-z0-9_\-]+$",
        max_length=128,
        description="'<robot-model plugin>:<model name>', e.g. robosuite:Panda (see `agile plugins list`)",
    )
    stiffness_n_per_m: float = Field(gt=0, description="translational (controlled) stiffness in N/m")
    repeatability_mm: float = Field(ge=0, description="pose repeatability ± in mm (ISO 9283)")
    base: Pose = Field(default_factory=Pose, description="robot base in the cell frame")
    tool: Pose = Field(default_factory=Pose, description="flange -> tool centre point")
    description: str = Field(default="", max_length=2000, description="free text shown in listings")
    joint_frictionloss_nm: list[Annotated[float, Field(ge=0)]] | None = Field(
        default=None, description="Coulomb friction loss per joint in N·m (for robot models that do not provide it)")

    @property
    def family(self) -> str:
        return self.model.split(":", 1)[0]

    @property
    def model_name(self) -> str:
        return self.model.split(":", 1)[1]


# Plausible ranges of what a robot YAML describes (checked by the file loader, not the model:
# code may build virtual robots, e.g. the threshold evaluator's 1 N/m reference).
MAX_BASE_DISTANCE_M = 5.0  # a cell is a few metres across
STIFFNESS_RANGE_N_PER_M = (50.0, 100_000.0)  # compliant cobot ... stiff industrial arm under impedance control
MAX_REPEATABILITY_MM = 5.0  # ISO 9283 repeatability of any industrial arm is well below
MAX_TOOL_LENGTH_M = 1.0  # flange -> tool centre point


def implausible(spec: RobotSpec) -> list[tuple[str, str]]:
    """[(field, problem with its likely cause)] for values no real robot of a cell has; [] if plausible."""
    out = []
    base_m = math.hypot(*spec.base.pos_m)  # no overflow for a 1e200 typo
    if base_m > MAX_BASE_DISTANCE_M:
        out.append(("base.pos_m", f"{_vec(spec.base.pos_m)} puts the robot {base_m:.4g} m from the cell origin "
                    f"(more than {MAX_BASE_DISTANCE_M:g} m): millimetres in a metres field? "
                    f"{_vec(np.asarray(spec.base.pos_m) * 1e-3)} if so"))
    lo, hi = STIFFNESS_RANGE_N_PER_M
    k = spec.stiffness_n_per_m
    if k < lo:
        out.append(("stiffness_n_per_m", f"{k:g} N/m is below {lo:g} N/m: N/mm or kN/m in a N/m field? "
                    f"{k * 1e3:g} if so"))
    elif k > hi:
        out.append(("stiffness_n_per_m", f"{k:g} N/m is above {hi:,.0f} N/m: the arm's structural stiffness instead of "
                    f"its controlled one, or mN/m? a robot's controlled stiffness is {lo:g} to {hi:,.0f} N/m"))
    if spec.repeatability_mm > MAX_REPEATABILITY_MM:
        out.append(("repeatability_mm", f"{spec.repeatability_mm:g} mm is above {MAX_REPEATABILITY_MM:g} mm: "
                    f"micrometres in a millimetres field? {spec.repeatability_mm * 1e-3:g} if so"))
    tool_m = math.hypot(*spec.tool.pos_m)
    if tool_m > MAX_TOOL_LENGTH_M:
        out.append(("tool.pos_m", f"{_vec(spec.tool.pos_m)} is a {tool_m:.4g} m long tool (more than "
                    f"{MAX_TOOL_LENGTH_M:g} m): millimetres in a metres field? "
                    f"{_vec(np.asarray(spec.tool.pos_m) * 1e-3)} if so"))
    return out


def _vec(v) -> str:
    return "[" + ", ".join(f"{float(x):.6g}" for x in v) + "]"

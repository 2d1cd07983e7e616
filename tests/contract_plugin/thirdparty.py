"""A third-party plugin written only against agile_core.interfaces and docs/plugins.md.

It brings a task kind (``slot``: a square pin in a square slot), a robot-model
family (``gantry``: a three-axis Cartesian gantry with the tool pointing down)
and evaluators (``max_dx`` and three that break the contract on purpose).
tests/test_contract.py drops it in with AGILE_PLUGINS_PATH.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from agile_core.hookspecs import hookimpl
from agile_core.interfaces import RobotPath, Score, TaskGeometry

MM = 1e-3


# -- task kind ------------------------------------------------------------------
class SlotGeometry(BaseModel):
    model_config = ConfigDict(extra="forbid")

    kind: Literal["slot"]
    pin_mm: float = Field(gt=0, description="pin width (square section)")
    pin_length_mm: float = Field(gt=0)
    clearance_mm: float = Field(gt=0)
    depth_mm: float = Field(gt=0)


def _box(name, body, half, pos):
    return {"name": name, "body": body, "type": "box", "size_m": list(half), "pos_m": list(pos),
            "quat_wxyz": [1.0, 0.0, 0.0, 0.0]}


class SlotKind:
    name = "slot"
    geometry_model = SlotGeometry

    def build(self, geometry: SlotGeometry, data_dir: Path) -> TaskGeometry:
        h = geometry.pin_mm / 2 * MM
        gap = h + geometry.clearance_mm / 2 * MM
        d = geometry.depth_mm * MM
        wall = 5 * MM
        geoms = [
            _box("wall_px", "part", [wall / 2, gap + wall, d / 2], [gap + wall / 2, 0, -d / 2]),
            _box("wall_mx", "part", [wall / 2, gap + wall, d / 2], [-gap - wall / 2, 0, -d / 2]),
            _box("wall_py", "part", [gap, wall / 2, d / 2], [0, gap + wall / 2, -d / 2]),
            _box("wall_my", "part", [gap, wall / 2, d / 2], [0, -gap - wall / 2, -d / 2]),
            _box("floor", "part", [gap + wall, gap + wall, wall / 2], [0, 0, -d - wall / 2]),
            _box("pin", "object", [h, h, geometry.pin_length_mm / 2 * MM], [0, 0, geometry.pin_length_mm / 2 * MM]),
        ]
        return TaskGeometry(geoms, np.array([0.0, 0.0, -d]), geometry.pin_length_mm * MM, geometry.clearance_mm * MM)


# -- robot-model family ---------------------------------------------------------
R_FLANGE_DOWN = np.diag([1.0, -1.0, -1.0])  # tool z points down


class Gantry:
    """x, y, z prismatic axes along the base frame; the flange never turns."""

    joint_names = ["x", "y", "z"]
    q_lower_m = np.array([-1.0, -1.0, -1.0])
    q_upper_m = np.array([1.0, 1.0, 1.0])

    def __init__(self, spec):
        self.spec = spec
        self.T_world_base = spec.base.matrix()
        self.q_home = np.zeros(3)

    def fk(self, q):
        T = np.eye(4)
        T[:3, :3] = self.T_world_base[:3, :3] @ R_FLANGE_DOWN
        T[:3, 3] = self.T_world_base[:3, :3] @ np.asarray(q, dtype=float) + self.T_world_base[:3, 3]
        return T

    def jacobian_world(self, q):
        J = np.zeros((6, 3))
        J[:3] = self.T_world_base[:3, :3]
        return J

    def solve_path(self, T_world_object, T_flange_object, *, spin_free=False):
        T_world_object = np.asarray(T_world_object, dtype=float)
        T_world_flange_target = T_world_object @ np.linalg.inv(T_flange_object)
        R_base = self.T_world_base[:3, :3]
        q = (T_world_flange_target[:, :3, 3] - self.T_world_base[:3, 3]) @ R_base  # (n, 3) = R^T (p - p0)
        q_clipped = np.clip(q, self.q_lower_m, self.q_upper_m)
        T_world_flange = np.stack([self.fk(qk) for qk in q_clipped])
        T_world_obj = T_world_flange @ T_flange_object
        pos_res = np.linalg.norm(T_world_obj[:, :3, 3] - T_world_object[:, :3, 3], axis=1)
        R_err = np.einsum("nji,njk->nik", T_world_object[:, :3, :3], T_world_obj[:, :3, :3])
        rot_res = np.arccos(np.clip((np.trace(R_err, axis1=1, axis2=2) - 1) / 2, -1, 1))
        reasons = []
        if (np.abs(q - q_clipped) > 1e-9).any():
            reasons.append("out of the gantry's travel")
        if rot_res.max() > 1e-6:
            reasons.append(f"the gantry cannot turn the tool ({np.degrees(rot_res.max()):.1f} deg off)")
        return RobotPath(self.spec.name, q_clipped, T_world_flange, T_world_obj, pos_res, rot_res,
                         np.ones(len(q)), feasible=not reasons, reasons=reasons)


def _broken_factory(spec):
    raise RuntimeError("gantry controller offline")


# -- evaluators -----------------------------------------------------------------
class MaxDx:
    """Score = the largest force-normalized displacement on the path, mm, times ``scale``."""

    name = "max_dx"

    def __init__(self, scale: float = 1.0):
        self.scale = scale

    def evaluate(self, nominal, candidates, context):
        out = []
        for c in candidates:
            if not c.feasible:
                out.append(Score(name=c.name, feasible=False, score=None, reasons=list(c.reasons)))
                continue
            out.append(Score(name=c.name, feasible=True, score=float(np.max(c.dx_m)) * 1e3 * self.scale,
                             breakdown={"clearance_mm": context.clearance_m * 1e3}))
        return out


class Floats:
    name = "floats"

    def evaluate(self, nominal, candidates, context):
        return [1.0 for _ in candidates]


class Raises:
    name = "raises"

    def evaluate(self, nominal, candidates, context):
        raise RuntimeError("boom")


class TooFew:
    name = "too_few"

    def evaluate(self, nominal, candidates, context):
        return [Score(name=candidates[0].name, feasible=True, score=1.0)]


@hookimpl
def agile_register_task_kinds(register):
    register(SlotKind())


@hookimpl
def agile_register_robot_models(register):
    register("gantry", ["XYZ"], Gantry)
    register("brokengantry", ["XYZ"], _broken_factory)


@hookimpl
def agile_register_evaluators(register):
    register("max_dx", MaxDx)
    register("floats", Floats)
    register("raises", Raises)
    register("too_few", TooFew)

"""The data passed between plugins, and the protocols plugins implement.

Arrays are float64 numpy; shapes are given in comments. ``n`` is the number of
path points.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from agile_core.geometry import matrix_from_pos_quat, quat_wxyz_from_matrix
from agile_core.spec import RobotSpec


@dataclass(frozen=True)
class NominalPath:
    """The robot-agnostic assembly path of the insertion object.

    Poses are of the insertion-object frame in ``frame`` ("part" = the object
    frame of the receiving part, "world" = the cell), ordered start ->
    assembled (the reversed disassembly rollout).
    """

    task: str
    policy_sha256: str
    t_s: np.ndarray  # (n,) step times in seconds
    positions_m: np.ndarray  # (n, 3)
    quats_wxyz: np.ndarray  # (n, 4)
    frame: str = "part"

    def __post_init__(self):
        n = len(self.t_s)
        if self.positions_m.shape != (n, 3) or self.quats_wxyz.shape != (n, 4):
            raise ValueError(
                f"nominal path of task '{self.task}': positions {self.positions_m.shape} and "
                f"quaternions {self.quats_wxyz.shape} must be ({n}, 3) and ({n}, 4)"
            )

    def __len__(self) -> int:
        return len(self.t_s)

    def poses(self) -> np.ndarray:
        """(n, 4, 4) T_frame_object."""
        return matrix_from_pos_quat(self.positions_m, self.quats_wxyz)

    def transformed(self, T_world_part: np.ndarray) -> "NominalPath":
        """The same path with the receiving part measured at ``T_world_part`` (4, 4)."""
        if self.frame != "part":
            raise ValueError(f"path of task '{self.task}' is already in frame '{self.frame}'")
        T = np.asarray(T_world_part, dtype=float) @ self.poses()  # (n, 4, 4)
        return replace(self, positions_m=T[:, :3, 3].copy(), quats_wxyz=quat_wxyz_from_matrix(T), frame="world")

    def save(self, path: Path) -> None:
        """Write as a small ``.npz`` atomically (temp file + rename)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(
            tmp,
            task=self.task,
            policy_sha256=self.policy_sha256,
            frame=self.frame,
            t_s=self.t_s,
            positions_m=self.positions_m,
            quats_wxyz=self.quats_wxyz,
        )
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> "NominalPath":
        with np.load(path, allow_pickle=False) as z:
            return cls(
                task=str(z["task"]),
                policy_sha256=str(z["policy_sha256"]),
                frame=str(z["frame"]),
                t_s=z["t_s"].astype(float),
                positions_m=z["positions_m"].astype(float),
                quats_wxyz=z["quats_wxyz"].astype(float),
            )


@dataclass
class RobotPath:
    """One robot's realization of a path: IK result and verdict."""

    robot: str
    q: np.ndarray  # (n, dof) joint path, rad
    T_world_flange: np.ndarray  # (n, 4, 4) achieved by forward kinematics
    T_world_object: np.ndarray  # (n, 4, 4) achieved object poses (flange · T_flange_object)
    pos_residual_m: np.ndarray  # (n,) |p_target - p_achieved|
    rot_residual_rad: np.ndarray  # (n,) angle of R_target^T R_achieved
    manipulability: np.ndarray  # (n,) Yoshikawa sqrt(det(J J^T))
    feasible: bool
    reasons: list[str] = field(default_factory=list)


@dataclass
class Candidate:
    """What an evaluator gets per robot."""

    spec: RobotSpec
    path: RobotPath | None  # None when the robot was not solved (e.g. synthetic tests)
    dx_m: np.ndarray  # (n,) force-normalized displacement error per path point (eqs. 4-6)
    feasible: bool = True
    reasons: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def positions_m(self) -> np.ndarray | None:
        """(n, 3) realized object positions in the world, or None."""
        return None if self.path is None else self.path.T_world_object[:, :3, 3]


class Score(BaseModel):
    """One robot's evaluation. Lower ``score`` is better (G for the AIF)."""

    model_config = ConfigDict(extra="forbid")

    name: str
    feasible: bool
    score: float | None = Field(description="evaluator score, lower is better; None when infeasible")
    probability: float | None = Field(default=None, description="sigma(-G) over the feasible robots (eq. 11)")
    dx_mm: float | None = Field(default=None, description="worst force-normalized displacement error")
    reasons: list[str] = Field(default_factory=list)
    breakdown: dict[str, Any] = Field(default_factory=dict)


@runtime_checkable
class Task(Protocol):
    """An assembly task (see plugins/agile_tasks)."""

    name: str
    data_dir: Path


@runtime_checkable
class RobotModel(Protocol):
    """A robot with kinematics, built from a RobotSpec by a robot-model plugin."""

    spec: RobotSpec

    def solve_path(self, T_world_object: np.ndarray, T_flange_object: np.ndarray) -> RobotPath:
        """IK for every (n, 4, 4) object pose with the object held at T_flange_object (4, 4)."""


@runtime_checkable
class Evaluator(Protocol):
    """Scores robots on a nominal path."""

    name: str

    def evaluate(self, nominal: NominalPath, candidates: Sequence[Candidate]) -> list[Score]:
        """One Score per candidate, same order. ``nominal`` is in the world frame."""

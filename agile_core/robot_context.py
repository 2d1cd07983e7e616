"""A task's path in each robot's context: the pipeline step shared by ``agile reach`` and ``agile allocate``.

nominal path (part frame) -> ``transformed(T_world_part)`` -> per robot
``solve_path(T_world_object, T_flange_object)`` -> ReachResult.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any, MutableMapping, Sequence

import numpy as np

from agile_core import boundary
from agile_core.errors import AgileError, UsageError
from agile_core.geometry import invert, is_rigid, parse_target_pose, yaw_deg
from agile_core.interfaces import NominalPath, RobotPath
from agile_core.registry import Registry, default_registry
from agile_core.robots import LoadedRobot

# Where the receiving part sits unless --target-pose says otherwise: x,y,z in m [, yaw in deg].
DEFAULT_TARGET_POSE = "0,0,0.1"


@dataclass
class ReachResult:
    """Per robot: the solved path of one task at one part pose."""

    task: str
    T_world_part: np.ndarray  # (4, 4)
    nominal_world: NominalPath
    robots: list[LoadedRobot]
    paths: list[RobotPath]
    spin_free: bool = False  # the tool, not the arm, turns the object about its axis

    def to_dict(self) -> dict[str, Any]:
        """The ``agile reach --json`` document."""
        p = self.T_world_part
        return {
            "task": self.task,
            "target_pose": {"pos_m": [float(v) for v in p[:3, 3]], "yaw_deg": yaw_deg(p)},
            "path_points": len(self.nominal_world),
            "spin_free": self.spin_free,
            "robots": [
                {
                    "name": r.spec.name,
                    "model": r.spec.model,
                    "feasible": bool(path.feasible),
                    "reasons": list(path.reasons),
                    "max_residual_mm": float(np.max(path.pos_residual_m) * 1e3),
                    "max_rot_residual_deg": float(np.degrees(np.max(path.rot_residual_rad))),
                    "min_manipulability": float(np.min(path.manipulability)),
                    "source": str(r.source),
                }
                for r, path in zip(self.robots, self.paths)
            ],
        }


def target_pose_matrix(target_pose: str | np.ndarray | None) -> np.ndarray:
    """``"x,y,z[,yaw_deg]"``, a (4, 4) matrix or None (the cell default) -> T_world_part."""
    if target_pose is None:
        target_pose = DEFAULT_TARGET_POSE
    if isinstance(target_pose, str):
        try:
            return parse_target_pose(target_pose)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    T = np.asarray(target_pose, dtype=float)
    if T.shape != (4, 4) or not is_rigid(T):
        raise UsageError(f"target pose must be 'x,y,z[,yaw_deg]' or a rigid (4, 4) matrix, got {T.tolist()}")
    return T


def reach_nominal(
    nominal_part: NominalPath,
    T_object_grasp: np.ndarray,
    robots: Sequence[LoadedRobot],
    T_world_part: np.ndarray,
    registry: Registry | None = None,
    models: Sequence[Any] | None = None,
    spin_free: bool = False,
    path_cache: MutableMapping | None = None,
) -> ReachResult:
    """Solve ``nominal_part`` (frame "part") for every robot with the part at ``T_world_part`` (4, 4).

    ``T_object_grasp`` (4, 4) is the task's grasp frame in the object frame;
    each robot holds the object at ``spec.tool @ invert(T_object_grasp)``.
    ``models`` reuses already built robot models (one per robot).
    ``spin_free``: the tool spins the object about its axis (screwing), see
    ``RobosuiteRobot.solve_path``. ``path_cache``: solved paths by (robot, poses, tool, spin), reused when
    the same robot is asked for the same path again (a warm cell re-allocating a task).
    """
    if nominal_part.frame != "part":
        raise AgileError(f"nominal path of task '{nominal_part.task}' is in frame '{nominal_part.frame}', expected 'part'")
    T_object_grasp = np.asarray(T_object_grasp, dtype=float)
    if T_object_grasp.shape != (4, 4) or not is_rigid(T_object_grasp):
        raise AgileError(f"task '{nominal_part.task}': T_object_grasp is not a rigid (4, 4) transform: {T_object_grasp.tolist()}")
    bad = np.flatnonzero(~(np.isfinite(nominal_part.positions_m).all(1) & np.isfinite(nominal_part.quats_wxyz).all(1)))
    if len(bad):
        raise AgileError(
            f"nominal path of task '{nominal_part.task}': pose at step {int(bad[0])} is not finite (NaN or inf)"
            + (f", and {len(bad) - 1} more steps" if len(bad) > 1 else "")
            + "; regenerate it"
        )
    norm = np.linalg.norm(nominal_part.quats_wxyz, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > 1e-3)
    if len(bad):
        raise AgileError(
            f"nominal path of task '{nominal_part.task}': quaternion at step {int(bad[0])} has norm {norm[bad[0]]:.4g}, "
            "expected a unit quaternion (w, x, y, z); regenerate it"
        )
    registry = registry or default_registry()
    nominal_world = nominal_part.transformed(T_world_part)
    T_world_object = nominal_world.poses()  # (n, 4, 4)
    paths = []
    for i, robot in enumerate(robots):
        model = models[i] if models is not None else registry.robot_model(robot.spec)
        T_flange_object = robot.spec.tool.matrix() @ invert(T_object_grasp)
        if path_cache is None:
            paths.append(boundary.solve_path(model, T_world_object, T_flange_object, spin_free))
            continue
        key = hashlib.sha256(robot.spec.model_dump_json().encode() + T_world_object.tobytes()
                             + T_flange_object.tobytes() + bytes([spin_free])).hexdigest()
        if key not in path_cache:
            path_cache[key] = boundary.solve_path(model, T_world_object, T_flange_object, spin_free)
        paths.append(path_cache[key])
    return ReachResult(
        nominal_part.task, np.asarray(T_world_part, dtype=float), nominal_world, list(robots), paths, spin_free
    )

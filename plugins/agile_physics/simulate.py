"""Monte Carlo physics runs of one task by one robot (the ``agile simulate`` engine)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agile_core import boundary
from agile_core.errors import UsageError
from agile_core.geometry import invert, quat_wxyz_from_matrix
from agile_core.interfaces import NominalPath, RobotPath
from agile_core.path_timing import DEFAULT_SPEED_LIMIT_M_PER_S, path_times_s
from agile_core.robot_spec import RobotSpec
from agile_physics.controller import DEFAULT_ROT_LEVER_M, ImpedanceGains, stiffness_matrix
from agile_physics.noise import DEFAULT_LOCALIZATION_MM, run_seeds, sample_run_errors
from agile_physics.run import RunResult, execute
from agile_physics.scene import DEFAULT_FRICTION, Scene, build_scene

DEFAULT_SUCCESS_TOL_MM = 1.0
JOINT_FRICTION = ("robosuite", "none")


@dataclass(frozen=True)
class PhysicsOptions:
    """Everything a physics run can be told; defaults are documented in docs/physics.md."""

    localization_mm: float = DEFAULT_LOCALIZATION_MM  # per-axis sigma of the part localization error
    localization_yaw_deg: float = 0.0  # sigma of the part's yaw error about its insertion axis
    repeatability_scale: float = 1.0  # multiplies every robot's YAML repeatability (0 = perfect robot)
    speed_limit_m_per_s: float = DEFAULT_SPEED_LIMIT_M_PER_S
    friction: float = DEFAULT_FRICTION  # object/part sliding friction
    joint_friction: str = "robosuite"  # "robosuite" keeps robosuite's joint friction loss, "none" removes it
    rot_lever_m: float = DEFAULT_ROT_LEVER_M
    success_tol_mm: float | None = None  # None: the task's goal tolerance, else 1 mm

    def __post_init__(self):
        if self.joint_friction not in JOINT_FRICTION:
            raise UsageError(f"joint friction '{self.joint_friction}' unknown; choose one of {', '.join(JOINT_FRICTION)}")
        for name in ("localization_mm", "localization_yaw_deg", "repeatability_scale"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise UsageError(f"{name} must be a finite number >= 0, got {v}")


def _median(values) -> float | None:
    v = [x for x in values if x is not None and np.isfinite(x)]
    return float(np.median(v)) if v else None


@dataclass
class RobotSimulation:
    """The runs of one robot on one task, and their summary."""

    task: str
    robot: str
    stiffness_n_per_m: float
    repeatability_mm: float
    feasible: bool
    reasons: list[str] = field(default_factory=list)
    runs: list[RunResult] = field(default_factory=list)

    def ok_runs(self) -> list[RunResult]:
        return [r for r in self.runs if r.status == "ok"]

    def summary(self) -> dict:
        """The figures of ``agile simulate``: medians over the stable runs."""
        ok = self.ok_runs()
        return {
            "task": self.task,
            "robot": self.robot,
            "feasible": self.feasible,
            "reasons": list(self.reasons),
            "runs": len(self.runs),
            "stable_runs": len(ok),
            "unstable_runs": len(self.runs) - len(ok),
            "touched_runs": sum(r.touched for r in ok),
            "success_rate": (sum(r.success for r in ok) / len(ok)) if ok else None,
            "peak_contact_force_n": _median(r.peak_contact_force_n for r in ok),
            "mean_contact_force_n": _median(r.mean_contact_force_n for r in ok),
            "hold_contact_force_n": _median(r.hold_contact_force_n for r in ok),
            "contact_fraction": _median(r.contact_fraction for r in ok),
            "rms_deviation_mm": _median(r.rms_deviation_mm for r in ok),
            "max_deviation_mm": _median(r.max_deviation_mm for r in ok),
            "final_error_mm": _median(r.final_error_mm for r in ok),
            "wall_time_s": _median(r.wall_time_s for r in self.runs),
            "stiffness_n_per_m": self.stiffness_n_per_m,
            "repeatability_mm": self.repeatability_mm,
        }


def flange_offset(scene: Scene, robot_model, q: np.ndarray) -> np.ndarray:
    """(4, 4) ``T_hand_flange``: where the robot plugin's flange sits in robosuite's hand body.

    Compared at one configuration, so the physics scene holds the object exactly
    where the kinematic model (and hence the IK path) put it.
    """
    scene.set_q(q)
    return invert(scene.T_world_hand()) @ robot_model.fk(q)


def simulate_robot(
    task,
    spec: RobotSpec,
    robot_model,
    T_world_part: np.ndarray,
    *,
    runs: int = 5,
    seed: int = 0,
    options: PhysicsOptions = PhysicsOptions(),
    robot_path: RobotPath | None = None,
    nominal: NominalPath | None = None,
    run_slice: slice = slice(None),  # which of the ``runs`` seeded runs to do (executors split a robot's runs)
) -> RobotSimulation:
    """Run ``runs`` seeded insertions of ``task`` by ``spec``'s robot with the part measured at ``T_world_part``.

    ``robot_path`` (the robot-context IK of the nominal world path) is solved
    here when not given; an infeasible path is reported, not simulated.
    Run ``i`` uses the same localization error for every robot (same ``seed``).
    """
    if runs < 1:
        raise UsageError(f"--runs must be >= 1, got {runs}")
    nominal_part = nominal if nominal is not None else task.nominal_path()
    nominal_world = nominal_part.transformed(T_world_part)
    T_nom = nominal_world.poses()  # (n, 4, 4) planned object poses for the measured part
    T_flange_object = spec.tool.matrix() @ invert(task.T_object_grasp)
    if robot_path is None:
        # A threaded task is driven by a spinning tool (the arm follows position and axis only).
        robot_path = boundary.solve_path(robot_model, T_nom, T_flange_object, bool(task.spins_tool))
    sim = RobotSimulation(task.name, spec.name, spec.stiffness_n_per_m, spec.repeatability_mm, robot_path.feasible,
                          list(robot_path.reasons))
    if not robot_path.feasible:
        return sim
    scene = build_scene(spec.model_name, spec.base.matrix(), task.geoms(), T_world_part, T_flange_object,
                        friction=options.friction)
    T_hand_flange = flange_offset(scene, robot_model, robot_path.q[0])
    if not np.allclose(T_hand_flange, np.eye(4), atol=1e-6):
        # The plugin's flange is not robosuite's hand body: rebuild with the object where the IK put it.
        scene = build_scene(spec.model_name, spec.base.matrix(), task.geoms(), T_world_part, T_flange_object,
                            T_hand_flange=T_hand_flange, friction=options.friction)
    if options.joint_friction == "none":
        scene.model.dof_frictionloss[:] = 0.0
    gains = ImpedanceGains(stiffness_matrix(spec.stiffness_n_per_m, options.rot_lever_m))
    times = path_times_s(T_nom, nominal_part.t_s, options.speed_limit_m_per_s)
    T_part_assembled = np.asarray(task.T_part_assembled, dtype=float)
    tol_mm = options.success_tol_mm
    if tol_mm is None:
        tol_mm = float(task.success_tolerance_m) * 1e3
    m = scene.model
    for run_seed in run_seeds(seed, runs)[run_slice]:
        err = sample_run_errors(
            run_seed,
            spec.repeatability_mm * 1e-3 * options.repeatability_scale,
            options.localization_mm * 1e-3,
            np.deg2rad(options.localization_yaw_deg),
        )
        T_true = T_world_part @ err.T_measured_true
        m.body_pos[scene.part_body_id] = T_true[:3, 3]
        m.body_quat[scene.part_body_id] = quat_wxyz_from_matrix(T_true)
        # Command what the arm realizes (for screwing: without the tool's spin), plus its repeatability offset.
        T_cmd = np.array(robot_path.T_world_object, dtype=float)
        T_cmd[:, :3, 3] += err.robot_offset_world_m
        res = execute(scene, gains, T_cmd, times, robot_path.q[0], robot_path.q, T_nom, T_true @ T_part_assembled,
                      tol_mm * 1e-3, seed=run_seed)
        res.localization_mm = [float(v) for v in err.localization_m * 1e3]
        res.robot_offset_mm = [float(v) for v in err.robot_offset_world_m * 1e3]
        sim.runs.append(res)
    return sim

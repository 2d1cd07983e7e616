"""The contract between core and plugins: the data passed between them and the protocols plugins implement.

If core calls it, a Protocol here names it. Arrays are float64 numpy; shapes
are given in comments (``n`` path points, ``dof`` joints). Frames are in the
names: ``T_a_b`` is the (4, 4) pose of frame b in frame a. Lengths are metres,
angles radians, unless a name says otherwise (``_mm``, ``_deg``).

Plugin output is checked where it enters core (:mod:`agile_core.boundary`),
so a plugin that breaks this contract gets a one-line error naming it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, Protocol, Sequence, TypedDict, runtime_checkable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from agile_core.geometry import matrix_from_pos_quat, quat_wxyz_from_matrix
from agile_core.robot_spec import RobotSpec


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
    offset_m: np.ndarray | None = None  # (n, 3) expected displacement of the tip off its path, world (e.g. a stall)
    # (n,) share of parts on which it has been stopped off its path by each point; the last: the share not assembled
    fail_share: np.ndarray | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def positions_m(self) -> np.ndarray | None:
        """(n, 3) realized object positions in the world (the solved path plus ``offset_m``), or None."""
        if self.path is None:
            return None
        p = self.path.T_world_object[:, :3, 3]
        return p if self.offset_m is None else p + self.offset_m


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


class Geom(TypedDict, total=False):
    """One collision geom of a task, in its body's frame, with MuJoCo size semantics.

    ``body`` is "part" (the receiving part, part frame: origin at the mouth of
    the hole on its top face, +z out of the part) or "object" (the insertion
    object, object frame: origin at its tip, +z away from the tip). ``type``
    is box (size = half sizes), cylinder / capsule (radius, half length),
    sphere (radius) or mesh (``mesh_file``: an absolute path to an STL/OBJ in
    the body frame, metres; ``size_m`` unused).
    """

    name: str
    body: Literal["part", "object"]
    type: Literal["box", "cylinder", "capsule", "sphere", "mesh"]
    size_m: list[float]
    pos_m: list[float]  # (3,)
    quat_wxyz: list[float]  # (4,)
    mesh_file: str


@dataclass(frozen=True)
class TaskGeometry:
    """What a task kind builds from the ``geometry:`` section of a task.yaml."""

    geoms: list[Geom]
    assembled_pos_m: np.ndarray  # (3,) object tip in the part frame, assembled
    object_length_m: float  # tip -> held end, along the object's +z
    clearance_m: float  # diametral clearance of the fit
    thread_pitch_m: float | None = None  # axial advance per turn; None = no thread
    thread_tolerance_m: float = 0.0  # axial play off the helix while the thread is engaged
    unscrew_sign: float = 1.0  # sign of the z rotation that unscrews (+1 right-hand, -1 left-hand)
    # Along the axis, how far below the assembled pose the part stops the object (a blind hole's bottom, a
    # screw head's face): 0 = it rests there when assembled; math.inf = nothing stops it (a through-hole).
    # A part localized too close presses the object on it with the spring's push (docs/physics.md §3a).
    seat_gap_m: float = 0.0


@runtime_checkable
class TaskKind(Protocol):
    """A family of tasks (peg_in_hole, screwing, …) that task.yaml files name as ``geometry.kind``.

    Registered with ``agile_register_task_kinds``. ``geometry_model`` is the
    pydantic model of the ``geometry:`` section (``extra="forbid"``, a
    ``kind: Literal[name]`` field, lengths in mm); ``build`` is pure (no I/O
    except reading files the geometry names, relative to ``data_dir``).
    """

    name: str
    geometry_model: type[BaseModel]

    def build(self, geometry: BaseModel, data_dir: Path) -> TaskGeometry:
        """The collision geometry and frames of one validated geometry section."""
        ...


@runtime_checkable
class Task(Protocol):
    """An assembly task: what allocation, reach, recording and the physics check use.

    Registered with ``agile_register_tasks``. Frames: see :class:`Geom`.
    """

    name: str  # unique across plugins
    data_dir: Path  # where its files live (shown by `agile tasks list`)

    @property
    def description(self) -> str: ...

    @property
    def kind(self) -> str:
        """The task kind's name (``geometry.kind``)."""
        ...

    def nominal_path(self) -> NominalPath:
        """The shipped assembly path, frame "part", start -> assembled. Raises AgileError if there is none."""
        ...

    @property
    def T_object_grasp(self) -> np.ndarray:
        """(4, 4) where the gripper holds the object, in the object frame (+z toward the tip)."""
        ...

    @property
    def T_part_assembled(self) -> np.ndarray:
        """(4, 4) object frame in the part frame when assembled."""
        ...

    @property
    def clearance_m(self) -> float:
        """Diametral clearance of the fit (m): the tolerance evaluators and the threshold calibrate on."""
        ...

    @property
    def spins_tool(self) -> bool:
        """True when the tool, not the arm, turns the object about its axis (screwing)."""
        ...

    @property
    def success_tolerance_m(self) -> float:
        """How close to the assembled pose counts as assembled (m)."""
        ...

    @property
    def seat_gap_m(self) -> float:
        """How far past the assembled pose the part stops the object along the axis (m; inf: nothing does)."""
        ...

    def geoms(self) -> list[Geom]:
        """Collision geometry of the part and the object, each in its body frame (a fresh list)."""
        ...


@runtime_checkable
class LearnableTask(Task, Protocol):
    """A task the learning plugin can train: the kinematic environment's settings and the policy files."""

    @property
    def goal_cloud_box_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo (3,), hi (3,)) box of goal positions of the object tip, part frame."""
        ...

    @property
    def env(self) -> Any:
        """:class:`agile_core.task_file.EnvSettings`: action bounds, tolerances, episode length."""
        ...

    @property
    def ppo(self) -> Any:
        """:class:`agile_core.task_file.PPOSettings`: the learner's defaults for this task."""
        ...

    @property
    def thread_pitch_m(self) -> float | None: ...

    @property
    def thread_tolerance_m(self) -> float: ...

    @property
    def unscrew_sign(self) -> float: ...

    @property
    def policy_path(self) -> Path:
        """Where the shipped policy lives (may not exist yet)."""
        ...

    @property
    def nominal_file(self) -> Path:
        """Where the shipped nominal path lives (may not exist yet)."""
        ...


@runtime_checkable
class RobotModel(Protocol):
    """A robot with kinematics, built from a RobotSpec by a robot-model family's factory.

    Joint vectors ``q`` are (dof,) in rad; ``T_world_*`` include the spec's base pose.
    """

    spec: RobotSpec

    @property
    def joint_names(self) -> list[str]:
        """(dof,) names of the actuated joints, in the order of q."""
        ...

    @property
    def q_home(self) -> np.ndarray:
        """(dof,) the reference posture (the one the catalogue figures are quoted at)."""
        ...

    def fk(self, q: np.ndarray) -> np.ndarray:
        """(4, 4) T_world_flange at q."""
        ...

    def jacobian_world(self, q: np.ndarray) -> np.ndarray:
        """(6, dof) flange Jacobian, linear rows first, world axes (LOCAL_WORLD_ALIGNED)."""
        ...

    def solve_path(self, T_world_object: np.ndarray, T_flange_object: np.ndarray, *,
                   spin_free: bool = False) -> RobotPath:
        """IK for every (n, 4, 4) object pose with the object held at T_flange_object (4, 4).

        ``spin_free``: the tool turns the object about its z axis, so the
        arm only has to match that axis, not the angle about it. Infeasible
        points are reported in the RobotPath (``feasible``, ``reasons``), not raised.
        """
        ...


@runtime_checkable
class RobotVisuals(Protocol):
    """Optional for a RobotModel: meshes a recording can draw (else only the tool path is drawn)."""

    def visual_meshes(self) -> Any:
        """An object with ``names`` (k,), ``mesh_paths`` (k,) and ``placements(q) -> (k, 4, 4)`` world poses."""
        ...


@dataclass(frozen=True)
class EvaluationContext:
    """What an evaluator may know about the task and the cell besides the paths.

    Built by core per task; evaluators take it as an argument instead of
    reaching for a global registry.
    """

    task: str
    clearance_m: float  # the task's diametral clearance
    localization_m: float = 0.0  # the cell's part-localization error (1 sigma), shared by every robot
    # Per robot name, (S,) the deviation model's predicted outcome (hold force, N; lower is better) on S parts drawn
    # with common random numbers: what "probability = P(this robot gives the best outcome)" is counted on. None: absent.
    outcome_samples: dict[str, np.ndarray] | None = None
    make_evaluator: Any = None  # (name, **options) -> Evaluator, for evaluators that wrap another
    # Δx (m) of the cell's reference robot under the deviation model in use (agile_core.deviation.reference_dx_m:
    # mean stiffness, repeatability = the clearance, no joint friction, this cell's localization). None: absent.
    reference_dx_m: float | None = None


@dataclass
class StepScores:
    """Per-step values of an evaluator, one (n_planes, n_steps) array per candidate (None if infeasible)."""

    values: list[np.ndarray | None]
    policy_step: np.ndarray  # (n_steps,) policy step of each column
    window: np.ndarray  # (n_steps,) window index of each column
    plane_names: list[str]
    quantity: str  # unit/meaning of the values, e.g. "G_nats" or "displacement_mm"


@runtime_checkable
class Evaluator(Protocol):
    """Scores robots on a nominal path; lower is better.

    Registered with ``agile_register_evaluators`` as ``register(name, factory)``;
    ``factory(**options)`` gets the ``-o KEY=VALUE`` options, which core checks
    against the factory's keyword parameters first (unknown names and wrong
    types are a one-line error naming the evaluator and its options).
    """

    name: str

    def evaluate(self, nominal: NominalPath, candidates: Sequence[Candidate],
                 context: EvaluationContext) -> list[Score]:
        """One Score per candidate, same order, same names. ``nominal`` is in the world frame."""
        ...


@runtime_checkable
class StepEvaluator(Evaluator, Protocol):
    """Optional: an evaluator with per-step values (used by the threshold evaluator, plots and recordings)."""

    def step_scores(self, nominal: NominalPath, candidates: Sequence[Candidate],
                    context: EvaluationContext) -> StepScores:
        """Per-step values for every candidate (None for infeasible ones)."""
        ...


@runtime_checkable
class BeliefEvaluator(Evaluator, Protocol):
    """Optional: an evaluator with belief grids per step (drawn by recordings)."""

    def step_beliefs(self, nominal: NominalPath, candidates: Sequence[Candidate],
                     context: EvaluationContext) -> dict[str, np.ndarray]:
        """{robot: (n_planes, n_steps, N, N)} the state belief at the end of every policy step (feasible robots)."""
        ...

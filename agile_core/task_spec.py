"""Pydantic model of ``tasks/<name>/task.yaml``: geometry, goal cloud, env and PPO settings.

Lengths are millimetres in the file (that is how parts are dimensioned) and
metres everywhere in code. Every model forbids unknown fields so that a typo
is an error, not a silent default.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from agile_core.errors import ConfigError

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PegInHoleGeometry(_Strict):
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


class ScrewGeometry(_Strict):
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


class ConnectorGeometry(_Strict):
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


Geometry = Annotated[Union[PegInHoleGeometry, ScrewGeometry, ConnectorGeometry], Field(discriminator="kind")]


class GoalCloud(_Strict):
    """Axis-aligned box of goal positions of the object tip, in the part frame."""

    center_mm: Vec3
    half_extent_mm: Vec3 = Field(description="half sizes [x, y, z]; each must be > 0")

    @model_validator(mode="after")
    def _positive(self):
        bad = [v for v in self.half_extent_mm if not v > 0]
        if bad:
            raise ValueError(f"goal cloud half_extent_mm {self.half_extent_mm} must be > 0 on every axis (got {bad[0]:g})")
        return self


class EnvSettings(_Strict):
    """The kinematic environment: action bounds, tolerances, episode length."""

    max_step_mm: float = Field(gt=0, description="largest translation per step along each axis")
    max_rotation_deg: float = Field(default=0.0, ge=0, description="largest rotation about z per step (screwing)")
    max_steps: int = Field(gt=0, description="episode length before truncation")
    action_deadband: float = Field(
        default=0.25, ge=0, lt=1, description="|u| below this commands no motion on that axis (joystick dead band)"
    )
    collision_tolerance_mm: float = Field(
        ge=0, description="penetration MuJoCo may report before a move counts as blocked"
    )
    goal_tolerance_mm: float = Field(gt=0, description="goal reached when the tip is within this distance")
    distance_unit_mm: float = Field(
        default=10.0, gt=0, description="unit of r_d = -||p_g - p_o|| (the paper gives none; 10 = centimetres)"
    )
    step_time_s: float = Field(default=0.1, gt=0, description="time per step of the nominal path")
    workspace_half_extent_mm: Vec3 = Field(
        default_factory=lambda: [100.0, 100.0, 120.0], description="the tip is clamped to |x|,|y| and z <= this"
    )


class PPOSettings(_Strict):
    """PPO hyper-parameters (all overridable on the ``agile learn`` command line)."""

    frames: int = Field(ge=0, description="total environment steps (0 with --resume: only rewrite the nominal path)")
    n_envs: int = Field(default=256, gt=0)
    frames_per_batch: int = Field(default=16384, gt=0)
    epochs: int = Field(default=4, gt=0)
    minibatch_size: int = Field(default=4096, gt=0)
    lr: float = Field(default=3e-4, gt=0)
    gamma: float = Field(default=0.99, gt=0, le=1)
    lmbda: float = Field(default=0.95, gt=0, le=1)
    clip_epsilon: float = Field(default=0.2, gt=0)
    entropy_coeff: float = Field(default=1e-3, ge=0)
    critic_coeff: float = Field(default=0.5, ge=0)
    max_grad_norm: float = Field(default=1.0, gt=0)
    hidden: list[int] = Field(default_factory=lambda: [64, 64])
    init_std: float = Field(default=0.5, gt=0, description="initial policy std of the pre-tanh Gaussian")
    reward_scale: float = Field(default=0.01, gt=0, description="rewards are multiplied by this for the critic")


class TaskSpec(_Strict):
    """One assembly task, as written in ``tasks/<name>/task.yaml``."""

    model_config = ConfigDict(extra="forbid", title="agile task")

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_\-]*$")
    description: str = ""
    geometry: Geometry
    goal_cloud: GoalCloud
    env: EnvSettings
    ppo: PPOSettings

    @property
    def kind(self) -> str:
        return self.geometry.kind


def load_task_spec(path: Path) -> TaskSpec:
    """Read and validate a task YAML; any problem is a one-line ConfigError naming the file."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected a mapping of task fields, got {type(raw).__name__}")
    try:
        return TaskSpec.model_validate(raw)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = list(err["loc"])
        model: type[BaseModel] = TaskSpec
        if loc[:1] == ["geometry"] and len(loc) > 1 and loc[1] in _GEOMETRIES:
            model = _GEOMETRIES[loc.pop(1)]  # the union's tag is not a field the user wrote
        where = ".".join(str(p) for p in loc) or "(top level)"
        if err["type"] == "extra_forbidden":
            fields = ", ".join(_fields_at(model, loc[1:-1] if model is not TaskSpec else loc[:-1]))
            raise ConfigError(f"{path}: unknown field '{where}'; valid fields here: {fields}") from None
        raise ConfigError(f"{path}: {where}: {err['msg']}") from None


_GEOMETRIES = {m.model_fields["kind"].annotation.__args__[0]: m for m in (PegInHoleGeometry, ScrewGeometry, ConnectorGeometry)}


def _fields_at(model: type[BaseModel], loc) -> list[str]:
    """Field names valid at a location below ``model`` (for the unknown-field message)."""
    for part in loc:
        field = model.model_fields.get(str(part))
        ann = field.annotation if field is not None else None
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
            return []
        model = ann
    return list(model.model_fields)

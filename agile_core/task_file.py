"""Pydantic model of ``tasks/<name>/task.yaml``: geometry (checked by its task kind), goal cloud, env and PPO settings.

Lengths are millimetres in the file (that is how parts are dimensioned) and
metres everywhere in code. Every model forbids unknown fields so that a typo
is an error, not a silent default.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Mapping

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from agile_core.errors import ConfigError, UnknownNameError
from agile_core.safe_yaml import read_mapping

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class GeometrySection(BaseModel):
    """The ``geometry:`` section: ``kind`` names a registered task kind, whose model checks the rest."""

    model_config = ConfigDict(extra="allow")

    kind: str = Field(description="a registered task kind (see `agile plugins list`), e.g. peg_in_hole")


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

    model_config = ConfigDict(extra="forbid", title="agile task", allow_inf_nan=False)

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_\-]*$")
    description: str = ""
    geometry: GeometrySection
    goal_cloud: GoalCloud
    env: EnvSettings
    ppo: PPOSettings

    @property
    def kind(self) -> str:
        return self.geometry.kind


def _one_line(path: Path, exc: ValidationError, model: type[BaseModel], prefix: list[str]) -> ConfigError:
    err = exc.errors()[0]
    loc = [*prefix, *map(str, err["loc"])]
    where = ".".join(loc) or "(top level)"
    if err["type"] == "extra_forbidden":
        fields = ", ".join(_fields_at(model, [str(p) for p in err["loc"][:-1]]))
        return ConfigError(f"{path}: unknown field '{where}'; valid fields here: {fields}")
    return ConfigError(f"{path}: {where}: {err['msg']}")


def read_yaml_mapping(path: Path, what: str) -> dict:
    """A YAML file that must hold a mapping, read with the safe loader (bounded: see agile_core.safe_yaml)."""
    return read_mapping(path, what)


def load_task_spec(path: Path, kinds: Mapping[str, Any]) -> tuple[TaskSpec, BaseModel]:
    """Read and validate a task YAML against the registered ``kinds``: (spec, validated geometry).

    Any problem is a one-line ConfigError naming the file and the field.
    """
    path = Path(path)
    raw = read_yaml_mapping(path, "task")
    try:
        spec = TaskSpec.model_validate(raw)
    except ValidationError as exc:
        raise _one_line(path, exc, TaskSpec, []) from None
    kind = kinds.get(spec.geometry.kind)
    if kind is None:
        raise ConfigError(str(UnknownNameError.of("task kind", spec.geometry.kind, kinds,
                                                  context=f"{path}: geometry.kind: ",
                                                  hint="is the plugin that defines it loaded?")))
    try:
        geometry = kind.geometry_model.model_validate(spec.geometry.model_dump())
    except ValidationError as exc:
        raise _one_line(path, exc, kind.geometry_model, ["geometry"]) from None
    return spec, geometry


def task_json_schema(kinds: Mapping[str, Any]) -> dict:
    """The JSON Schema of task.yaml with ``geometry`` one of the registered kinds' models."""
    schema = TaskSpec.model_json_schema()
    defs = schema.setdefault("$defs", {})
    options = []
    for name in sorted(kinds):
        sub = kinds[name].geometry_model.model_json_schema()
        defs.update(sub.pop("$defs", {}))
        defs[sub.get("title", name)] = sub
        options.append({"$ref": f"#/$defs/{sub.get('title', name)}"})
    defs.pop("GeometrySection", None)
    schema["properties"]["geometry"] = {"oneOf": options} if options else {"type": "object"}
    return schema


def _fields_at(model: type[BaseModel], loc) -> list[str]:
    """Field names valid at a location below ``model`` (for the unknown-field message)."""
    for part in loc:
        field = model.model_fields.get(str(part))
        ann = field.annotation if field is not None else None
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
            return []
        model = ann
    return list(model.model_fields)

"""Find and validate drop-in robot YAML files.

Search order: the project's ``robots/``, every folder in ``AGILE_ROBOTS_PATH``
(os.pathsep-separated), then folders given with ``--robots-dir``. Two files
defining the same robot name are an error, wherever they live.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import yaml
from pydantic import ValidationError

from agile_core.errors import ConfigError, UnknownNameError
from agile_core.locations import PROJECT_ROOT
from agile_core.robot_spec import RobotSpec

ROBOTS_ENV = "AGILE_ROBOTS_PATH"


@dataclass(frozen=True)
class LoadedRobot:
    spec: RobotSpec
    source: Path


def robot_dirs(extra: Iterable[Path] = ()) -> list[Path]:
    dirs = [PROJECT_ROOT / "robots"]
    dirs += [Path(p) for p in os.environ.get(ROBOTS_ENV, "").split(os.pathsep) if p]
    dirs += [Path(p) for p in extra]
    seen, out = set(), []
    for d in dirs:
        key = d.resolve()
        if key not in seen:
            seen.add(key)
            out.append(d)
    return out


def format_validation_error(where: str, exc: ValidationError) -> str:
    """First pydantic error as '<file>: <field>: <problem>'."""
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"]) or "(top level)"
    if err["type"] == "extra_forbidden":
        fields = ", ".join(RobotSpec.model_fields) if len(err["loc"]) == 1 else "pos_m, rpy_deg"
        return f"{where}: unknown field '{loc}'; valid fields: {fields}"
    if err["type"] == "missing":
        return f"{where}: {loc}: required field is missing"
    return f"{where}: {loc}: {err['msg'].lower()}, got {err.get('input')!r}"


def load_robot_file(path: Path, model_names: Iterable[str] | None = None) -> RobotSpec:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: malformed YAML{at}: {problem}") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of robot fields (name, model, ...), got {type(data).__name__}")
    try:
        spec = RobotSpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(str(path), exc)) from None
    if model_names is not None:
        names = sorted(model_names)
        if spec.model not in names:
            raise UnknownNameError.of("robot model", spec.model, names, context=f"{path}: model: ")
    return spec


def load_robots(extra_dirs: Iterable[Path] = (), model_names: Iterable[str] | None = None) -> dict[str, LoadedRobot]:
    """Every robot from the search path, by name. Raises on the first bad file."""
    model_names = None if model_names is None else list(model_names)
    robots: dict[str, LoadedRobot] = {}
    for folder in robot_dirs(extra_dirs):
        if not folder.exists():
            if folder in [Path(p) for p in extra_dirs]:
                raise ConfigError(f"--robots-dir {folder}: no such directory")
            continue
        for path in sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")]):
            spec = load_robot_file(path, model_names)
            if spec.name in robots:
                raise ConfigError(
                    f"{path}: name: robot '{spec.name}' is already defined in {robots[spec.name].source}; "
                    "rename one of them"
                )
            robots[spec.name] = LoadedRobot(spec, path)
    return robots


def select_robots(robots: dict[str, LoadedRobot], names: str | None) -> list[LoadedRobot]:
    """``--robots a,b`` -> those robots in that order; None -> all."""
    if names is None:
        chosen = list(robots.values())
    else:
        wanted = [n.strip() for n in names.split(",") if n.strip()]
        unknown = [n for n in wanted if n not in robots]
        if unknown:
            raise UnknownNameError.of("robot", unknown[0], robots)
        chosen = [robots[n] for n in wanted]
    if not chosen:
        raise ConfigError("no robots to evaluate: add a YAML to robots/ or pass --robots-dir DIR")
    return chosen

"""Find and validate drop-in robot YAML files.

Search order: the project's ``robots/``, every folder in ``AGILE_ROBOTS_PATH``
(os.pathsep-separated), then folders given with ``--robots-dir``. Two files
defining the same robot name are an error, wherever they live.
"""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from pydantic import ValidationError

from agile_core.errors import ConfigError, UnknownNameError, UsageError, shown
from agile_core.locations import PROJECT_ROOT
from agile_core.robot_spec import RobotSpec, implausible
from agile_core.safe_yaml import read_mapping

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


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _did_you_mean(word: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f"did you mean '{close[0]}'?" if close else ""


def _model_hint(model: object, model_names: Iterable[str] | None) -> str:
    """'did you mean ...' for a model name: the family prefix added (Panda -> robosuite:Panda), else a close name."""
    if model_names is None or not isinstance(model, str):
        return ""
    names = sorted(model_names)
    prefixed = [n for n in names if ":" not in model and n.split(":", 1)[-1] == model]
    if prefixed:
        return f"did you mean '{prefixed[0]}'?"
    return _did_you_mean(model, names)


def format_validation_error(where: str, exc: ValidationError, model_names: Iterable[str] | None = None) -> str:
    """The most telling pydantic error as '<file>: <field>: <problem>'.

    An unknown field comes first: a typo'd key also leaves its real field missing, and
    "required field is missing" alone never names the typo.
    """
    errors = exc.errors(include_url=False)
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = ".".join(str(p) for p in err["loc"]) or "(top level)"
    if err["type"] == "extra_forbidden":
        fields = list(RobotSpec.model_fields) if len(err["loc"]) == 1 else ["pos_m", "rpy_deg"]
        hint = _did_you_mean(str(err["loc"][-1]), fields)
        valid = ", ".join(fields)
        return (f"{where}: unknown field '{loc}' — {hint} (valid fields: {valid})" if hint
                else f"{where}: unknown field '{loc}'; valid fields: {valid}")
    if err["type"] == "missing":
        return f"{where}: {loc}: required field is missing"
    # Only the first letter: the message may quote a regex pattern, which lowercasing would change.
    msg = err["msg"][:1].lower() + err["msg"][1:]
    hint = _model_hint(err.get("input"), model_names) if err["loc"] == ("model",) else ""
    return f"{where}: {loc}: {msg}, got {_short(err.get('input'))}" + (f"; {hint}" if hint else "")


def load_robot_file(path: Path, model_names: Iterable[str] | None = None) -> RobotSpec:
    """A robot YAML -> RobotSpec: safe YAML, the model's types, plausible values, a known model."""
    path = Path(path)
    data = read_mapping(path, "robot (name, model, ...)")
    try:
        spec = RobotSpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(str(path), exc, model_names)) from None
    problems = implausible(spec)
    if problems:
        field, why = problems[0]
        raise ConfigError(f"{path}: {field}: {why}")
    if model_names is not None:
        names = sorted(model_names)
        if spec.model not in names:
            raise UnknownNameError.of("robot model", spec.model, names, context=f"{path}: model: ",
                                      hint=_model_hint(spec.model, names))
    return spec


def _robot_files(folder: Path) -> list[Path]:
    return sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")])


def _check_folder(folder: Path, flag: str) -> None:
    """A folder the user named (``--robots-dir``, ``AGILE_ROBOTS_PATH``) must exist and hold robot files."""
    if not folder.is_dir():
        what = "no such directory" if not folder.exists() else "not a directory"
        raise ConfigError(f"{flag} {folder}: {what}; create it or fix the path")
    if not _robot_files(folder):
        raise ConfigError(f"{flag} {folder}: no robot files (*.yaml, *.yml) in it; "
                          "see `agile schema robot` for the format")


def load_robots(extra_dirs: Iterable[Path] = (), model_names: Iterable[str] | None = None) -> dict[str, LoadedRobot]:
    """Every robot from the search path, by name. Raises on the first bad file or named folder."""
    model_names = None if model_names is None else list(model_names)
    extra = [Path(p) for p in extra_dirs]
    for d in [Path(p) for p in os.environ.get(ROBOTS_ENV, "").split(os.pathsep) if p]:
        _check_folder(d, ROBOTS_ENV)
    for d in extra:
        _check_folder(d, "--robots-dir")
    robots: dict[str, LoadedRobot] = {}
    for folder in robot_dirs(extra):
        if not folder.is_dir():
            continue  # the project's robots/ may be absent in an installed copy
        for path in _robot_files(folder):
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
        twice = sorted({n for n in wanted if wanted.count(n) > 1})
        if twice:
            raise UsageError(f"--robots '{shown(names)}': robot '{shown(twice[0])}' is named more than once; "
                             "name each robot once")
        unknown = [n for n in wanted if n not in robots]
        if unknown:
            raise UnknownNameError.of("robot", unknown[0], robots)
        chosen = [robots[n] for n in wanted]
    if not chosen:
        raise ConfigError("no robots to evaluate: add a YAML to robots/ or pass --robots-dir DIR")
    return chosen

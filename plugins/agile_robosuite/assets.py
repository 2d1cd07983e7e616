"""Where robosuite keeps its robot MJCF, found without importing robosuite.

Importing ``robosuite`` prints warnings (no private macro file, no mink, ...)
and costs about a second; the kinematics only need the asset files.
"""

from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path

from agile_core.errors import ConfigError, UnknownNameError


@lru_cache(maxsize=1)
def robosuite_root() -> Path:
    """The installed ``robosuite`` package folder."""
    spec = importlib.util.find_spec("robosuite")
    if spec is None or not spec.submodule_search_locations:
        raise ConfigError("robosuite is not installed; install it with: pip install -c constraints.txt robosuite==1.5.1")
    return Path(list(spec.submodule_search_locations)[0])


def robot_xml_path(model_name: str, folders: dict[str, str]) -> Path:
    """robosuite's ``models/assets/robots/<folder>/robot.xml`` for a model name (e.g. "Panda")."""
    if model_name not in folders:
        raise UnknownNameError.of("robosuite model", model_name, folders)
    path = robosuite_root() / "models" / "assets" / "robots" / folders[model_name] / "robot.xml"
    if not path.is_file():
        raise ConfigError(
            f"robosuite model '{model_name}': {path} not found; reinstall robosuite==1.5.1 (pip install -c constraints.txt robosuite)"
        )
    return path

"""Shared fixtures: a hermetic plugin set, and the process-wide registry reset around env changes."""

from __future__ import annotations

import importlib.metadata as md
from pathlib import Path

import pytest

from agile_core.plugins import ALLOW_ENV, DROPIN_ENV, ENTRY_POINT_GROUP
from agile_core.registry import reset_default_registry

PROJECT = Path(__file__).resolve().parents[1]
ROBOT_YAMLS = sorted((PROJECT / "robots").glob("*.yaml"))

ROBOT = """\
name: {name}
model: robosuite:{model}
stiffness_n_per_m: {k}
repeatability_mm: {x}
base:
  pos_m: {pos}
  rpy_deg: [0, 0, {yaw}]
tool:
  pos_m: {tool}
"""


def robot_yaml(name="r", model="Panda", k=1500, x=0.1, pos=(0.0, -0.6, 0.0), yaw=90, tool=(0.0, 0.0, 0.1)) -> str:
    return ROBOT.format(name=name, model=model, k=k, x=x, pos=list(pos), yaw=yaw, tool=list(tool))

# The built-in plugins: this distribution's own entry points. Whatever else is installed stays out.
BUILTIN_PLUGINS = sorted(
    ep.name for ep in md.entry_points(group=ENTRY_POINT_GROUP) if ep.dist is not None and ep.dist.name == "agile-robotics"
)


@pytest.fixture(autouse=True)
def _hermetic_plugins(monkeypatch):
    """Tests run with the built-ins only (a test adds plugins by setting these itself)."""
    monkeypatch.setenv(ALLOW_ENV, ",".join(BUILTIN_PLUGINS))
    for var in (DROPIN_ENV, "AGILE_ROBOTS_PATH", "AGILE_TASKS_PATH"):
        monkeypatch.delenv(var, raising=False)


@pytest.fixture(autouse=True)
def _fresh_registry():
    reset_default_registry()
    yield
    reset_default_registry()


@pytest.fixture
def cli():
    """Invoke the real CLI in-process; returns the typer Result."""
    from typer.testing import CliRunner

    from agile_core.cli.main import build_app

    runner = CliRunner()

    def run(*args: str, **kw):
        return runner.invoke(build_app(), list(args), **kw)

    return run

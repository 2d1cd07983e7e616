"""Shared fixtures: the registry is process-wide, so reset it around env changes."""

from __future__ import annotations

from pathlib import Path

import pytest

from agile_core.registry import reset_default_registry

PROJECT = Path(__file__).resolve().parents[1]
ROBOT_YAMLS = sorted((PROJECT / "robots").glob("*.yaml"))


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

"""Plugin discovery, registration, failure isolation and the listing."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from agile_core.hookspecs import hookimpl
from agile_core.plugins import PluginHost
from agile_core.registry import Registry

PROJECT = Path(__file__).resolve().parents[1]


class _TaskPlugin:
    class _Task:
        name = "toy"
        data_dir = Path(".")

    @hookimpl
    def agile_register_tasks(self, register):
        register(self._Task())


class _BrokenAtRegistration:
    @hookimpl
    def agile_register_evaluators(self, register):
        raise RuntimeError("boom in registration")


def test_hook_registration_collects_tasks():
    host = PluginHost(entry_points=False)
    host.add(_TaskPlugin(), "toy-plugin")
    reg = Registry.build(host)
    assert list(reg.tasks) == ["toy"]
    assert reg.task_plugin["toy"] == "toy-plugin"
    assert host.infos["toy-plugin"].hooks == ["agile_register_tasks"]


def test_plugin_raising_in_registration_is_reported_and_others_keep_working():
    host = PluginHost(entry_points=False)
    host.add(_BrokenAtRegistration(), "broken")
    host.add(_TaskPlugin(), "toy-plugin")
    reg = Registry.build(host)
    assert "toy" in reg.tasks
    [failure] = reg.failures
    assert failure.name == "broken" and failure.stage == "agile_register_evaluators"
    assert "boom in registration" in failure.error


def test_unknown_names_list_the_choices():
    host = PluginHost(entry_points=False)
    host.add(_TaskPlugin(), "toy-plugin")
    reg = Registry.build(host)
    with pytest.raises(Exception, match=r"unknown task 'nope'; available: toy"):
        reg.task("nope")
    with pytest.raises(Exception, match=r"unknown evaluator 'x'; available: none"):
        reg.evaluator("x")


def test_builtins_come_from_the_agile_entry_point_group():
    host = PluginHost()
    info = host.infos["robosuite"]
    assert info.source == "entry point" and info.origin == "agile-robotics" and info.version
    assert "agile_register_robot_models" in info.hooks
    assert "robosuite:Panda" in Registry.build(host).model_names()


def test_allow_list_limits_what_loads(monkeypatch):
    monkeypatch.setenv("AGILE_LOAD_PLUGINS", "")
    assert PluginHost().infos == {}
    monkeypatch.setenv("AGILE_LOAD_PLUGINS", "robosuite")
    assert list(PluginHost().infos) == ["robosuite"]


def test_dropin_plugins_and_broken_import(tmp_path, monkeypatch, cli):
    (tmp_path / "good.py").write_text(
        textwrap.dedent(
            """
            from agile_core.hookspecs import hookimpl

            class _E:
                name = "always_zero"
                def evaluate(self, nominal, candidates):
                    return []

            @hookimpl
            def agile_register_evaluators(register):
                register("always_zero", _E)
            """
        )
    )
    (tmp_path / "bad.py").write_text("import this_module_does_not_exist\n")
    monkeypatch.setenv("AGILE_PLUGINS_PATH", str(tmp_path))
    monkeypatch.delenv("AGILE_LOAD_PLUGINS")
    result = cli("plugins", "list", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    by_name = {p["name"]: p for p in data["plugins"]}
    assert by_name["good"]["source"] == "drop-in"
    assert by_name["good"]["hooks"] == ["agile_register_evaluators"]
    assert "robosuite" in by_name  # the rest keep working
    [failure] = data["failures"]
    assert failure["name"] == "bad" and failure["stage"] == "import"
    assert "this_module_does_not_exist" in failure["error"]


def test_plugins_list_table(cli):
    result = cli("plugins", "list")
    assert result.exit_code == 0
    assert "robosuite" in result.stdout and "register_robot_models" in result.stdout


def test_third_party_example_package_installs_and_is_listed(tmp_path):
    """Really pip-install docs/examples/agile-example-plugin into a target dir and list it."""
    target = tmp_path / "site"
    # Build from a copy: setuptools writes build/ and *.egg-info next to the sources.
    example = tmp_path / "src"
    shutil.copytree(PROJECT / "docs" / "examples" / "agile-example-plugin", example)
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--no-index",
         "--target", str(target), str(example)],
        check=True,
        capture_output=True,
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), os.environ.get("PYTHONPATH", "")])}
    env.pop("AGILE_LOAD_PLUGINS")  # the test pins the built-ins; this one is about what else is installed
    out = subprocess.run(
        [sys.executable, "-c", "from agile_core.cli.main import main; main()", "plugins", "list", "--json"],
        check=True,
        capture_output=True,
        text=True,
        env=env,
    )
    plugins = {p["name"]: p for p in json.loads(out.stdout)["plugins"]}
    assert plugins["manipulability"]["origin"] == "agile-example-plugin"
    assert plugins["manipulability"]["version"] == "0.2.0"
    assert plugins["manipulability"]["hooks"] == ["agile_register_evaluators"]

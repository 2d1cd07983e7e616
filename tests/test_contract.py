"""A plugin author's proof: a third-party task kind, robot family and evaluator, end to end.

The plugin in tests/contract_plugin/thirdparty.py is written only against
agile_core.interfaces and docs/plugins.md; here it is dropped in with
AGILE_PLUGINS_PATH beside the built-ins, a task folder of its kind comes in
through AGILE_TASKS_PATH, robots of its family through --robots-dir, and
`agile allocate` / `agile reach` run on them through the real CLI.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from agile_core.interfaces import NominalPath

PLUGIN_DIR = Path(__file__).parent / "contract_plugin"
TASK = "slot_fit"


@pytest.fixture
def cell(tmp_path, monkeypatch):
    """The drop-in plugin loaded, one task folder of kind 'slot', two gantries and a broken one."""
    from conftest import BUILTIN_PLUGINS

    monkeypatch.setenv("AGILE_PLUGINS_PATH", str(PLUGIN_DIR))
    monkeypatch.setenv("AGILE_LOAD_PLUGINS", ",".join([*BUILTIN_PLUGINS, "thirdparty"]))
    tasks = tmp_path / "tasks"
    (tasks / TASK).mkdir(parents=True)
    (tasks / TASK / "task.yaml").write_text(yaml.safe_dump({
        "name": TASK,
        "description": "square pin in a square slot (third-party kind)",
        "geometry": {"kind": "slot", "pin_mm": 8, "pin_length_mm": 40, "clearance_mm": 0.3, "depth_mm": 15},
        "goal_cloud": {"center_mm": [0, 0, 40], "half_extent_mm": [10, 10, 5]},
        "env": {"max_step_mm": 1.0, "max_steps": 100, "collision_tolerance_mm": 0.01, "goal_tolerance_mm": 1.0},
        "ppo": {"frames": 1000},
    }))
    n = 41
    pos = np.zeros((n, 3))
    pos[:, 2] = np.linspace(0.04, -0.015, n)  # straight down into the slot
    NominalPath(TASK, "0" * 64, np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1))).save(
        tasks / TASK / "nominal.npz")
    monkeypatch.setenv("AGILE_TASKS_PATH", str(tasks))
    robots = tmp_path / "robots"
    robots.mkdir()
    for name, model, rep in (("gantry_fine", "gantry:XYZ", 0.02), ("gantry_coarse", "gantry:XYZ", 0.2),
                             ("gantry_broken", "brokengantry:XYZ", 0.02)):
        (robots / f"{name}.yaml").write_text(yaml.safe_dump({
            "name": name, "model": model, "stiffness_n_per_m": 1000, "repeatability_mm": rep,
            "base": {"pos_m": [0.0, 0.0, 0.5]}, "tool": {"pos_m": [0.0, 0.0, 0.05]},
        }))
    return robots


def _one_line_error(result, *patterns):
    assert result.exit_code == 1, result.output
    err = result.stderr.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for p in patterns:
        assert re.search(p, err), err
    return err


def test_plugin_is_listed_with_its_hooks(cell, cli):
    data = json.loads(cli("plugins", "list", "--json").stdout)
    [info] = [p for p in data["plugins"] if p["name"] == "thirdparty"]
    assert info["source"] == "drop-in"
    assert info["hooks"] == ["agile_register_evaluators", "agile_register_robot_models", "agile_register_task_kinds"]
    assert data["failures"] == []
    tasks = json.loads(cli("tasks", "list", "--json").stdout)
    assert any(t["name"] == TASK and t["description"].startswith("square pin") for t in tasks)


def test_allocate_and_reach_end_to_end(cell, cli):
    args = ["--robots-dir", str(cell), "--robots", "gantry_fine,gantry_coarse"]
    r = cli("allocate", TASK, *args, "--evaluator", "max_dx", "-o", "scale=2", "--realization", "paper", "--json")
    assert r.exit_code == 0, r.output
    report = json.loads(r.stdout)
    by_name = {x["name"]: x for x in report["robots"]}
    assert report["chosen"] == "gantry_fine"
    assert all(x["feasible"] for x in by_name.values())
    # static Δx (paper eqs. 4-6): equal stiffness, so Δx = repeatability; score = 2 × Δx in mm
    assert by_name["gantry_fine"]["score"] == pytest.approx(2 * 0.02)
    assert by_name["gantry_coarse"]["score"] == pytest.approx(2 * 0.2)
    assert by_name["gantry_fine"]["breakdown"]["clearance_mm"] == pytest.approx(0.3)  # from the context
    # the built-in AIF scores the third-party task and robots too
    r = cli("allocate", TASK, *args, "--json")
    assert r.exit_code == 0, r.output
    default = json.loads(r.stdout)
    assert default["chosen"] == "gantry_fine"
    # the gantry plugin has no joint friction figures: the physical model's documented fallback says so
    assert all("no joint friction figures" in " ".join(x["reasons"]) for x in default["robots"])
    r = cli("reach", TASK, *args, "--json")
    assert r.exit_code == 0, r.output
    reach = json.loads(r.stdout)
    assert [x["feasible"] for x in reach["robots"]] == [True, True]
    assert max(x["max_residual_mm"] for x in reach["robots"]) < 1e-6


def test_a_target_the_gantry_cannot_turn_to_is_infeasible_with_its_reason(cell, cli):
    r = cli("reach", TASK, "--robots-dir", str(cell), "--robots", "gantry_fine", "--target-pose", "0,0,0.1,30",
            "--json")
    assert r.exit_code == 0, r.output
    [robot] = json.loads(r.stdout)["robots"]
    assert not robot["feasible"] and "cannot turn the tool" in robot["reasons"][0]


@pytest.mark.parametrize(
    "evaluator, patterns",
    [
        ("floats", [r"evaluator 'floats' \(plugin 'thirdparty'\) returned a float for robot 'gantry_fine'"]),
        ("raises", [r"evaluator 'raises' \(plugin 'thirdparty'\) raised RuntimeError: boom"]),
        ("too_few", [r"evaluator 'too_few' \(plugin 'thirdparty'\) returned 1 scores for 2 robots"]),
    ],
)
def test_an_evaluator_breaking_the_contract_is_one_line_naming_it(cell, cli, evaluator, patterns):
    r = cli("allocate", TASK, "--robots-dir", str(cell), "--robots", "gantry_fine,gantry_coarse",
            "--evaluator", evaluator)
    _one_line_error(r, *patterns)


def test_unknown_and_mistyped_options_name_that_evaluator(cell, cli):
    base = ["allocate", TASK, "--robots-dir", str(cell), "--robots", "gantry_fine", "--evaluator", "max_dx"]
    _one_line_error(cli(*base, "-o", "foo=1"), r"unknown option\(s\) foo for evaluator 'max_dx'; valid: scale$")
    _one_line_error(cli(*base, "-o", "scale=big"), r"evaluator 'max_dx': option scale='big': .*number")


def test_a_robot_model_that_raises_is_one_line_naming_its_family(cell, cli):
    r = cli("reach", TASK, "--robots-dir", str(cell), "--robots", "gantry_broken")
    _one_line_error(r, r"robot-model family 'brokengantry' \(plugin 'thirdparty'\) building robot 'gantry_broken' "
                       r"raised RuntimeError: gantry controller offline")


def test_a_task_yaml_naming_an_unloaded_kind_says_so(cell, cli, monkeypatch):
    from conftest import BUILTIN_PLUGINS

    monkeypatch.setenv("AGILE_LOAD_PLUGINS", ",".join(BUILTIN_PLUGINS))  # the kind's plugin is not loaded
    r = cli("reach", TASK, "--robots", "panda")
    _one_line_error(r, r"task.yaml: geometry.kind: unknown task kind 'slot'; available: connector_insertion, mesh, "
                       r"peg_in_hole, screwing.*plugin")


def test_schema_lists_every_registered_kind(cell, cli):
    schema = json.loads(cli("schema", "task").stdout)
    kinds = {d["properties"]["kind"]["const"] for d in schema["$defs"].values()
             if "kind" in d.get("properties", {}) and "const" in d["properties"]["kind"]}
    assert {"slot", "peg_in_hole", "screwing", "connector_insertion"} <= kinds


def test_a_task_without_a_seat_gap_is_told_what_to_add():
    """The physical model needs the task's seat gap; a Task plugin without it gets one line naming the member."""
    import math

    from agile_core.cell import seat_gap_m
    from agile_core.errors import AgileError, PluginError

    class Old:
        name = "old_task"

    class Through(Old):
        seat_gap_m = math.inf

    class Bad(Old):
        seat_gap_m = -1e-3

    with pytest.raises(PluginError, match=r"old_task.*no seat_gap_m.*0\.0 if the object rests.*math\.inf"):
        seat_gap_m(Old())
    assert seat_gap_m(Through()) == math.inf
    with pytest.raises(AgileError, match=r"seat_gap_m -0\.001 must be >= 0"):
        seat_gap_m(Bad())

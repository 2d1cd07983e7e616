"""``agile reach``: the path of a task through each robot's IK, as a report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agile_core.errors import AgileError
from agile_core.geometry import pose_to_matrix
from agile_core.interfaces import NominalPath
from agile_core.robot_context import reach_nominal
from agile_core.robots import load_robots
from test_ik import T_OBJECT_GRASP, T_WORLD_PART

DROPIN_TASK = '''
import numpy as np
from agile_core.geometry import pose_to_matrix
from agile_core.hookspecs import hookimpl
from agile_core.interfaces import NominalPath


class VerticalApproach:
    """60 mm straight down onto the hole in 2 mm steps, held 50 mm up the object."""

    name = "synthetic_approach"
    data_dir = None
    description = "synthetic vertical approach"
    kind = "synthetic"
    T_object_grasp = pose_to_matrix([0.0, 0.0, 0.05], [180, 0, 0])
    T_part_assembled = np.eye(4)
    clearance_m = 2e-4
    spins_tool = False
    success_tolerance_m = 1e-3
    seat_gap_m = 0.0

    def geoms(self):
        return []

    def nominal_path(self):
        n = 31
        pos = np.zeros((n, 3))
        pos[:, 2] = np.linspace(0.06, 0.0, n)
        quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        return NominalPath("synthetic_approach", "0" * 64, np.arange(n) * 0.1, pos, quat)


class Screw(VerticalApproach):
    """6.4 turns of an M8x1.25 screw going 8 mm in."""

    name = "synthetic_screw"
    thread_pitch_m = 1.25e-3
    spins_tool = True

    def nominal_path(self):
        n = 161
        angle = np.linspace(0.0, 2 * np.pi * 6.4, n)
        pos = np.zeros((n, 3))
        pos[:, 2] = 8e-3 - angle / (2 * np.pi) * self.thread_pitch_m
        quat = np.stack([np.cos(angle / 2), 0 * angle, 0 * angle, np.sin(angle / 2)], axis=1)
        return NominalPath("synthetic_screw", "0" * 64, np.arange(n) * 0.1, pos, quat)


@hookimpl
def agile_register_tasks(register):
    register(VerticalApproach())
    register(Screw())
'''


def synthetic_nominal(n=31, nan_at=None) -> NominalPath:
    pos = np.zeros((n, 3))
    pos[:, 2] = np.linspace(0.06, 0.0, n)
    if nan_at is not None:
        pos[nan_at, 1] = np.nan
    return NominalPath("synthetic", "0" * 64, np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1)))


@pytest.fixture
def robots():
    return list(load_robots().values())


def test_reach_nominal_default_cell_is_feasible_for_every_robot(robots):
    result = reach_nominal(synthetic_nominal(), T_OBJECT_GRASP, robots, T_WORLD_PART)
    doc = result.to_dict()
    assert doc["task"] == "synthetic" and doc["path_points"] == 31
    assert doc["target_pose"] == {"pos_m": [0.0, 0.0, 0.1], "yaw_deg": 0.0}
    assert [r["name"] for r in doc["robots"]] == [r.spec.name for r in robots]
    for r, path in zip(doc["robots"], result.paths):
        assert r["feasible"] is True and r["reasons"] == []
        assert r["max_residual_mm"] <= 0.01
        assert r["min_manipulability"] == pytest.approx(float(path.manipulability.min()))
    # The world path really is the part-frame path moved to the part pose.
    np.testing.assert_allclose(result.nominal_world.positions_m[:, 2], np.linspace(0.16, 0.1, 31))
    np.testing.assert_allclose(result.paths[0].T_world_object[:, :3, 3], result.nominal_world.positions_m, atol=1e-8)


def test_part_out_of_reach_is_infeasible_for_all(robots):
    result = reach_nominal(synthetic_nominal(), T_OBJECT_GRASP, robots, pose_to_matrix([3.0, 0.0, 0.1], [0, 0, 0]))
    for r in result.to_dict()["robots"]:
        assert r["feasible"] is False
        assert r["reasons"][0].startswith(f"{r['name']}: unreachable at step 0 by ")
        assert r["max_residual_mm"] > 1000.0


def test_nan_in_the_nominal_path_names_the_step(robots):
    with pytest.raises(AgileError, match=r"nominal path of task 'synthetic': pose at step 4 is not finite"):
        reach_nominal(synthetic_nominal(nan_at=4), T_OBJECT_GRASP, robots, T_WORLD_PART)


def test_zero_quaternion_in_the_nominal_path_names_the_step(robots):
    nominal = synthetic_nominal()
    nominal.quats_wxyz[9] = 0.0
    with pytest.raises(AgileError, match=r"quaternion at step 9 has norm 0, expected a unit quaternion"):
        reach_nominal(nominal, T_OBJECT_GRASP, robots, T_WORLD_PART)


def test_non_rigid_grasp_is_an_error(robots):
    bad = T_OBJECT_GRASP.copy()
    bad[0, 1] = 0.5
    with pytest.raises(AgileError, match="T_object_grasp is not a rigid"):
        reach_nominal(synthetic_nominal(), bad, robots, T_WORLD_PART)


@pytest.fixture
def synthetic_task(tmp_path, monkeypatch):
    (tmp_path / "synthetic_approach_task.py").write_text(DROPIN_TASK)
    from conftest import BUILTIN_PLUGINS

    monkeypatch.setenv("AGILE_PLUGINS_PATH", str(tmp_path))
    monkeypatch.setenv("AGILE_LOAD_PLUGINS", ",".join([*BUILTIN_PLUGINS, "synthetic_approach_task"]))
    return "synthetic_approach"


def test_cli_reach_json(cli, synthetic_task):
    result = cli("reach", synthetic_task, "--robots", "panda,ur5e", "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["task"] == synthetic_task
    assert [r["name"] for r in doc["robots"]] == ["panda", "ur5e"]
    for r in doc["robots"]:
        assert {"name", "feasible", "reasons", "max_residual_mm", "min_manipulability"} <= set(r)
        assert r["feasible"] is True and r["max_residual_mm"] <= 0.01 and r["min_manipulability"] > 0.05


def test_cli_reach_table_and_target_pose(cli, synthetic_task):
    result = cli("reach", synthetic_task, "--target-pose", "0,0,0.1,30")
    assert result.exit_code == 0, result.output
    assert "yaw 30 deg" in result.stdout
    for name in ("panda", "ur5e", "iiwa"):
        assert name in result.stdout
    far = cli("reach", synthetic_task, "--robots", "iiwa", "--target-pose", "2.5,0,0.1", "--json")
    assert far.exit_code == 0, far.output
    (r,) = json.loads(far.stdout)["robots"]
    assert r["feasible"] is False and "iiwa: unreachable at step 0 by" in r["reasons"][0]


def test_cli_reach_bad_input(cli, synthetic_task):
    bad_pose = cli("reach", synthetic_task, "--target-pose", "0,0")
    assert bad_pose.exit_code == 2
    assert "--target-pose '0,0': expected x,y,z" in bad_pose.stderr
    unknown = cli("reach", "no_such_task")
    assert unknown.exit_code == 1
    assert "unknown task 'no_such_task'; available:" in unknown.stderr and synthetic_task in unknown.stderr
    unknown_robot = cli("reach", synthetic_task, "--robots", "ur6")
    assert unknown_robot.exit_code == 1 and "unknown robot 'ur6'" in unknown_robot.stderr


def test_cli_reach_screwing_assumes_a_spinning_tool(cli, synthetic_task):
    auto = cli("reach", "synthetic_screw", "--robots", "panda", "--json")
    assert auto.exit_code == 0, auto.output
    doc = json.loads(auto.stdout)
    assert doc["spin_free"] is True and doc["path_points"] == 161
    assert doc["robots"][0]["feasible"] is True, doc["robots"][0]["reasons"]
    held = json.loads(cli("reach", "synthetic_screw", "--robots", "panda", "--no-tool-spin", "--json").stdout)
    assert held["spin_free"] is False
    assert held["robots"][0]["feasible"] is False and held["robots"][0]["reasons"]


TASKS = sorted(p.parent.name for p in (Path(__file__).resolve().parents[1] / "tasks").glob("*/task.yaml"))


@pytest.mark.parametrize("task_name", TASKS)
def test_shipped_tasks_grasps_are_reachable_in_the_default_cell(task_name, robots):
    # The real task's grasp and assembled pose, with a synthetic path (the trained nominal paths ship separately):
    # 60 mm straight down onto the assembled pose, turning with the thread for screwing.
    from agile_core.registry import default_registry

    task = default_registry().task(task_name)
    n = 31
    s = np.linspace(0.0, 1.0, n)
    pos = np.tile(task.assembled_pos_m, (n, 1))
    pos[:, 2] += 0.06 * (1.0 - s)
    angle = np.zeros(n)
    if task.spins_tool:
        angle = task.unscrew_sign * -(0.06 * (1.0 - s)) / task.thread_pitch_m * 2 * np.pi
    quat = np.stack([np.cos(angle / 2), 0 * angle, 0 * angle, np.sin(angle / 2)], axis=1)
    nominal = NominalPath(task_name, "0" * 64, s, pos, quat)
    result = reach_nominal(nominal, task.T_object_grasp, robots, T_WORLD_PART, spin_free=task.spins_tool)
    for r in result.to_dict()["robots"]:
        assert r["feasible"], r["reasons"]
        assert r["max_residual_mm"] <= 0.01 and r["min_manipulability"] > 0.05


@pytest.mark.parametrize("task_name", TASKS)
def test_cli_reach_on_a_shipped_task(cli, task_name):
    from agile_core.registry import default_registry

    task = default_registry().task(task_name)
    if not (task.data_dir / "nominal.npz").exists():
        pytest.skip(f"{task_name}: no trained nominal path shipped yet (agile learn {task_name})")
    result = cli("reach", task_name, "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["task"] == task_name and doc["path_points"] == len(task.nominal_path())
    assert doc["spin_free"] is (task_name == "screwing")
    assert [r["name"] for r in doc["robots"]] == ["iiwa", "panda", "ur5e"]
    for r in doc["robots"]:
        assert r["feasible"] is True, r["reasons"]
        assert r["max_residual_mm"] <= 0.01 and r["min_manipulability"] > 0.05

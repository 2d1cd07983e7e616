"""The three task plugins: real MuJoCo geometry, frames, fits, and the bad-input errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from agile_core.errors import ConfigError
from agile_core.collision import BatchCollider
from agile_learning.kinematic import goal_cloud_box_m, validate_goal_cloud
from agile_core.task_file import load_task_spec
from agile_tasks.task import AssemblyTask

PROJECT = Path(__file__).resolve().parents[1]
TASKS = ["peg_in_hole", "screwing", "connector_insertion"]
IDENTITY_Q = np.array([[1.0, 0.0, 0.0, 0.0]])


def task(name: str) -> AssemblyTask:
    return AssemblyTask(PROJECT / "tasks" / name)


def penetration_m(t: AssemblyTask, pos_m) -> np.ndarray:
    """(k,) signed MuJoCo distance of the object at (k, 3) tip positions, identity orientation."""
    pos_m = np.atleast_2d(pos_m)
    c = BatchCollider(t.geoms(), len(pos_m))
    return c.min_distance_m(pos_m, np.repeat(IDENTITY_Q, len(pos_m), axis=0))


@pytest.mark.parametrize("name", TASKS)
def test_task_scene_compiles_and_assembled_pose_is_free(name):
    t = task(name)
    from agile_core.task_scene import scene_xml

    model = mujoco.MjModel.from_xml_string(scene_xml(t.name, t.geoms(), object_pos_m=t.assembled_pos_m))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.body("object").xpos, t.assembled_pos_m)
    # At the assembled pose the object may touch the part but not penetrate it.
    assert all(data.contact.dist[: data.ncon] > -1e-9)
    for g in t.geoms():
        assert set(g) == {"name", "body", "type", "size_m", "pos_m", "quat_wxyz"}
        assert g["body"] in ("part", "object") and len(g["pos_m"]) == 3 and len(g["quat_wxyz"]) == 4
    # Grasp at the held end, its z pointing toward the tip (down the insertion axis when assembled).
    T = t.T_object_grasp
    np.testing.assert_allclose(T[:3, :3], np.diag([1.0, -1.0, -1.0]))
    assert T[2, 3] > 0.0
    np.testing.assert_allclose(t.insertion_axis, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(t.clearance_m, 0.2e-3)


def test_peg_in_hole_dimensions_and_fit():
    t = task("peg_in_hole")
    peg = next(g for g in t.geoms() if g["name"] == "peg")
    np.testing.assert_allclose(peg["size_m"][0] * 2, 10e-3)  # Ø10 mm
    np.testing.assert_allclose(t.assembled_pos_m, [0.0, 0.0, -20e-3])  # 20 mm deep
    a = t.assembled_pos_m
    # Radial play is 0.1 mm: a 0.09 mm shift is free, 0.15 mm penetrates the wall by ~0.05 mm.
    d = penetration_m(t, [a + [0.09e-3, 0, 0], a + [0, -0.09e-3, 0], a + [0.15e-3, 0, 0], a + [0, 0, -0.5e-3]])
    assert d[0] > -1e-9 and d[1] > -1e-9
    np.testing.assert_allclose(d[2], -0.05e-3, atol=0.01e-3)
    assert d[3] < -0.4e-3  # through the hole bottom


def test_connector_straight_line_to_goal_collides_but_bent_path_is_free():
    t = task("connector_insertion")
    a = t.assembled_pos_m
    lo, hi = goal_cloud_box_m(t)
    rng = np.random.default_rng(3)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    goals = np.vstack([corners, rng.uniform(lo, hi, (24, 3))])
    s = np.linspace(0.0, 1.0, 401)[:, None]  # 401 points: < 0.2 mm apart along every line
    for g in goals:
        line = a + s * (g - a)
        assert penetration_m(t, line).min() < -0.1e-3, f"straight line to {g} does not collide"
    # Sideways by 1.3 mm to free the hook, then straight up: collision-free.
    side = a + np.linspace(0, 1, 30)[:, None] * np.array([-1.3e-3, 0, 0])
    up = side[-1] + np.linspace(0, 1, 200)[:, None] * np.array([0, 0, 30e-3])
    assert penetration_m(t, np.vstack([side, up])).min() > -1e-9


def test_screw_geometry_head_seats_on_top_face():
    t = task("screwing")
    np.testing.assert_allclose(t.thread_pitch_m, 1.25e-3)
    a = t.assembled_pos_m
    d = penetration_m(t, [a + [0, 0, -0.3e-3], a + [0.08e-3, 0, 0]])
    assert d[0] < -0.25e-3  # screwing in further drives the head into the part
    assert d[1] > -1e-9


def test_task_registered_through_plugin():
    from agile_core.registry import default_registry

    reg = default_registry()
    assert {"peg_in_hole", "screwing", "connector_insertion"} <= set(reg.tasks)
    assert reg.task("peg_in_hole").spec.geometry.kind == "peg_in_hole"


# -- bad input: one line naming the file and the problem -----------------------


def _task_copy(tmp_path: Path, name: str, edit) -> AssemblyTask:
    d = tmp_path / name
    shutil.copytree(PROJECT / "tasks" / name, d, ignore=shutil.ignore_patterns("*.pt", "*.npz"))
    raw = yaml.safe_load((d / "task.yaml").read_text())
    edit(raw)
    (d / "task.yaml").write_text(yaml.safe_dump(raw))
    return AssemblyTask(d)


def test_unknown_field_is_one_line_error(tmp_path):
    t = _task_copy(tmp_path, "peg_in_hole", lambda r: r["env"].update(max_stepz_mm=2))
    with pytest.raises(ConfigError) as e:
        t.spec
    msg = str(e.value)
    assert "\n" not in msg and str(t.data_dir / "task.yaml") in msg and "env.max_stepz_mm" in msg
    assert "max_step_mm" in msg  # the valid choices are listed


@pytest.mark.parametrize("extent", [[10.0, 0.0, 5.0], [10.0, 10.0, -5.0]])
def test_goal_cloud_without_extent_is_rejected(tmp_path, extent):
    t = _task_copy(tmp_path, "screwing", lambda r: r["goal_cloud"].update(half_extent_mm=extent))
    with pytest.raises(ConfigError) as e:
        t.spec
    msg = str(e.value)
    assert "\n" not in msg and "task.yaml" in msg and "goal_cloud" in msg and "> 0" in msg


def test_goal_cloud_intersecting_part_is_rejected(tmp_path):
    t = _task_copy(tmp_path, "connector_insertion", lambda r: r["goal_cloud"].update(center_mm=[0, 0, 2]))
    with pytest.raises(ConfigError) as e:
        validate_goal_cloud(t)
    msg = str(e.value)
    assert "\n" not in msg and str(t.data_dir / "task.yaml") in msg and "intersects the target part" in msg
    validate_goal_cloud(task("connector_insertion"))  # the shipped one is fine


def test_bad_yaml_and_schema_cli(tmp_path, cli):
    p = tmp_path / "task.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_task_spec(p, {})
    r = cli("schema", "task")
    assert r.exit_code == 0 and '"goal_cloud"' in r.output and '"additionalProperties": false' in r.output


def test_unknown_geometry_field_names_the_geometry_fields(tmp_path):
    t = _task_copy(tmp_path, "peg_in_hole", lambda r: r["geometry"].update(chamfer_mm=1.0))
    with pytest.raises(ConfigError, match=r"unknown field 'geometry.chamfer_mm'; valid fields here: kind, peg_diameter_mm"):
        t.spec


def _task_folder(root: Path, name: str) -> Path:
    (root / name).mkdir(parents=True)
    shutil.copyfile(PROJECT / "tasks" / "peg_in_hole" / "task.yaml", root / name / "task.yaml")
    return root / name


def test_a_task_folder_shadowed_by_an_earlier_one_is_a_warning(tmp_path, monkeypatch, cli):
    import json
    import os

    first, second = _task_folder(tmp_path / "a", "dup"), _task_folder(tmp_path / "b", "dup")
    monkeypatch.setenv("AGILE_TASKS_PATH", os.pathsep.join([str(first.parent), str(second.parent)]))
    result = cli("tasks", "list", "--json")
    assert result.exit_code == 0, result.output
    assert (f"warning: AGILE_TASKS_PATH: task folder '{second}' is not loaded: task 'dup' is already loaded from "
            f"'{first}'; rename one of the folders") in result.stderr
    rows = {r["name"]: r for r in json.loads(result.stdout)}
    assert rows["dup"]["data_dir"] == str(first)


def test_the_shipped_tasks_folder_named_again_in_the_path_is_quiet(monkeypatch, cli):
    monkeypatch.setenv("AGILE_TASKS_PATH", str(PROJECT / "tasks"))
    result = cli("tasks", "list", "--json")
    assert result.exit_code == 0 and "warning" not in result.stderr, result.stderr

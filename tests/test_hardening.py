"""Issue 16: every bad input a clear error, nothing lost, the same answer twice.

Each test reproduces one defect a new user hit on main (the issue's list) and
checks the fix on the real commands, real robosuite models and real MuJoCo scenes.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import robot_yaml
from agile_core.errors import ConfigError

PROJECT = Path(__file__).resolve().parents[1]
AGILE = [str(Path(sys.executable).parent / "agile")]

# The robosuite arms docs/robots.md names that the shipped cell (panda, ur5e, iiwa) does not use,
# placed 0.5-0.6 m from the part like the shipped robots (every one can follow the peg path there).
EXTRA_ARMS = {
    "sawyer_x": ("Sawyer", [-0.3, 0.5196, 0.0], -60.0),
    "jaco_x": ("Jaco", [-0.5, 0.0, 0.0], 0.0),
    "kinova3_x": ("Kinova3", [-0.25, -0.433, 0.0], 60.0),
}


@pytest.fixture(scope="module")
def extra_arms(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("arms")
    for name, (model, pos, yaw) in EXTRA_ARMS.items():
        (d / f"{name}.yaml").write_text(robot_yaml(name, model, 2000, 0.1, pos, yaw))
    return d


def run_agile(*args: str, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([*AGILE, *args], capture_output=True, text=True, timeout=timeout, cwd=PROJECT,
                          env={**os.environ, **(env or {})})


def one_line_error(result, code: int = 1) -> str:
    """The CLI's error contract: exit code, nothing on stdout, one 'error: ' line, no traceback."""
    assert result.exit_code == code, (result.exit_code, result.output)
    assert "Traceback" not in result.stderr
    lines = [ln for ln in result.stderr.strip().splitlines() if not ln.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    return lines[0]


# -- every robosuite arm docs/robots.md names works in every command ----------------------------------

def test_robots_md_names_exactly_the_catalog():
    from agile_robosuite.catalog import CATALOG

    text = (PROJECT / "docs" / "robots.md").read_text()
    listed = re.search(r"Models of the `robosuite` family[^:]*:\s*(.+?)\.\s", text, re.S).group(1)
    assert sorted(re.findall(r"`(\w+)`", listed)) == sorted(CATALOG)
    assert set(CATALOG) == {"Panda", "UR5e", "IIWA"} | {m for m, _, _ in EXTRA_ARMS.values()}


@pytest.mark.parametrize("model", ["Panda", "UR5e", "IIWA", "Sawyer", "Jaco", "Kinova3"])
def test_every_arm_has_a_body_to_record(model):
    # Sawyer's collision geoms are all primitives: on main visuals.py stacked an empty list.
    from agile_core.robot_spec import RobotSpec
    from agile_robosuite.model import RobosuiteRobot

    robot = RobosuiteRobot(RobotSpec(name="r", model=f"robosuite:{model}", stiffness_n_per_m=1000,
                                     repeatability_mm=0.1))
    vis = robot.visual_meshes()
    assert len(vis.names) >= 6, vis.names  # a body per link at least
    assert all((m is None) != (s is None) for m, s in zip(vis.mesh_paths, vis.shapes))
    P = vis.placements(robot.q_home)
    assert P.shape == (len(vis.names), 4, 4) and np.all(np.isfinite(P))
    # The geometry moves with the arm: the hand's geoms are placed at the flange's FK.
    q2 = robot.q_home + 0.3
    assert np.abs(vis.placements(q2) - P).max() > 1e-3


@pytest.mark.parametrize("model", ["Panda", "UR5e", "IIWA", "Sawyer", "Jaco", "Kinova3"])
def test_every_arm_builds_a_physics_scene(model):
    # Sawyer's head mesh is too thin for a volume: on main MuJoCo refused to compile the scene.
    from agile_core.registry import default_registry
    from agile_physics.scene import build_scene

    task = default_registry().task("peg_in_hole")
    scene = build_scene(model, np.eye(4), task.geoms(), np.eye(4), np.eye(4))
    assert scene.dof in (6, 7) and len(scene.object_geom_ids) and len(scene.part_geom_ids)


@pytest.mark.slow
def test_every_arm_in_allocate_record_plot_and_validate(extra_arms, tmp_path):
    rrd, png = tmp_path / "six.rrd", tmp_path / "six.png"
    alloc = run_agile("allocate", "peg_in_hole", "--robots-dir", str(extra_arms), "--record", str(rrd),
                      "--plot", str(png), "--json")
    assert alloc.returncode == 0, alloc.stderr[-2000:]
    doc = json.loads(alloc.stdout)
    assert sorted(r["model"].split(":")[1] for r in doc["robots"]) == sorted(
        ["Panda", "UR5e", "IIWA", "Sawyer", "Jaco", "Kinova3"])
    assert all(r["feasible"] for r in doc["robots"]), [r["reasons"] for r in doc["robots"]]
    verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(rrd)],
                            capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0, verify.stderr
    assert png.stat().st_size > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["six.png", "six.rrd"]  # no temporary left

    val = run_agile("validate", "peg_in_hole", "--robots-dir", str(extra_arms), "--runs", "1", "--json")
    assert val.returncode == 0, val.stderr[-2000:]
    rows = {r["robot"]: r for r in json.loads(val.stdout)["robots"]}
    for name in EXTRA_ARMS:
        assert rows[name]["feasible"] and rows[name]["stable_runs"] == 1, rows[name]


@pytest.mark.slow
def test_simulate_a_sawyer(extra_arms):
    sim = run_agile("simulate", "peg_in_hole", "--robot", "sawyer_x", "--robots-dir", str(extra_arms),
                    "--runs", "1", "--json")
    assert sim.returncode == 0, sim.stderr[-2000:]
    s = json.loads(sim.stdout)
    assert s["robot"] == "sawyer_x" and s["feasible"] and s["stable_runs"] == 1
    assert s["final_error_mm"] < 1.0


# -- exit 0 and silence where a user made a mistake ----------------------------------------------------

def test_robots_path_pointing_nowhere_is_an_error(tmp_path, monkeypatch, cli):
    monkeypatch.setenv("AGILE_ROBOTS_PATH", str(tmp_path / "nowhere"))
    line = one_line_error(cli("robots", "list"))
    assert "AGILE_ROBOTS_PATH" in line and "nowhere: no such directory" in line


def test_empty_robots_dir_is_an_error(tmp_path, cli):
    (tmp_path / "notes.txt").write_text("robots go here")
    line = one_line_error(cli("allocate", "peg_in_hole", "--robots-dir", str(tmp_path)))
    assert f"--robots-dir {tmp_path}: no robot files (*.yaml, *.yml) in it" in line


def test_plugins_path_pointing_nowhere_warns(tmp_path, monkeypatch, cli):
    monkeypatch.setenv("AGILE_PLUGINS_PATH", str(tmp_path / "nowhere"))
    result = cli("plugins", "list", "--json")
    assert result.exit_code == 0
    assert f"warning: AGILE_PLUGINS_PATH: folder '{tmp_path / 'nowhere'}' does not exist" in result.stderr
    assert json.loads(result.stdout)["warnings"]


def test_plugin_allow_list_typo_warns_with_did_you_mean(monkeypatch, cli):
    monkeypatch.setenv("AGILE_LOAD_PLUGINS", "robosuit,aif")
    result = cli("plugins", "list")
    assert result.exit_code == 0
    assert ("warning: AGILE_LOAD_PLUGINS names 'robosuit', which is no installed plugin; "
            "did you mean 'robosuite'?") in result.stderr
    assert "'aif'" not in result.stderr  # a correct name is not flagged


def test_capacity_without_assign_is_refused(cli):
    line = one_line_error(cli("allocate", "peg_in_hole", "screwing", "--capacity", "2"), code=2)
    assert "--capacity 2: only applies to a joint assignment; add --assign" in line


def test_same_robot_twice_is_refused(cli):
    line = one_line_error(cli("allocate", "peg_in_hole", "--robots", "panda,panda"), code=2)
    assert "robot 'panda' is named more than once" in line


def test_target_pose_in_millimetres_is_refused(cli):
    line = one_line_error(cli("allocate", "peg_in_hole", "--target-pose", "0,0,100"), code=2)
    assert "the part would be 100 m from the cell origin" in line
    assert "millimetres in a metres field? 0,0,0.1 if so" in line
    line = one_line_error(cli("reach", "peg_in_hole", "--target-pose", "500,0,100,30"), code=2)
    assert "millimetres in a metres field? 0.5,0,0.1,30 if so" in line


# -- plausibility: units a person gets wrong -----------------------------------------------------------

IMPLAUSIBLE = [
    ("base in mm", dict(pos=(-600, 0, 0)), "base.pos_m: [-600, 0, 0] puts the robot 600 m from the cell origin "
     "(more than 5 m): millimetres in a metres field? [-0.6, 0, 0] if so"),
    ("stiffness in kN/m", dict(k=1.5), "stiffness_n_per_m: 1.5 N/m is below 50 N/m: N/mm or kN/m in a N/m field? "
     "1500 if so"),
    ("stiffness huge", dict(k=2e6), "stiffness_n_per_m: 2e+06 N/m is above 100,000 N/m"),
    ("repeatability in um", dict(x=100), "repeatability_mm: 100 mm is above 5 mm: micrometres in a millimetres "
     "field? 0.1 if so"),
    ("tool in mm", dict(tool=(0, 0, 100)), "tool.pos_m: [0, 0, 100] is a 100 m long tool (more than 1 m): "
     "millimetres in a metres field? [0, 0, 0.1] if so"),
]


@pytest.mark.parametrize("fields,message", [i[1:] for i in IMPLAUSIBLE], ids=[i[0] for i in IMPLAUSIBLE])
def test_implausible_robot_is_refused_with_the_likely_cause(tmp_path, cli, fields, message):
    (tmp_path / "mm.yaml").write_text(robot_yaml("mm_robot", **fields))
    line = one_line_error(cli("robots", "list", "--robots-dir", str(tmp_path)))
    assert line == f"error: {tmp_path / 'mm.yaml'}: {message}" or message in line, line


@pytest.mark.parametrize("fields", [dict(pos=(4.9, 0, 0)), dict(k=50), dict(k=100_000), dict(x=5), dict(x=0),
                                    dict(tool=(0, 0, 1.0))])
def test_plausible_limits_are_accepted(tmp_path, fields):
    from agile_core.robots import load_robot_file

    (tmp_path / "ok.yaml").write_text(robot_yaml("ok", **fields))
    assert load_robot_file(tmp_path / "ok.yaml").name == "ok"


def test_robot_yaml_that_is_not_utf8_or_nan_is_one_line(tmp_path, cli):
    (tmp_path / "latin1.yaml").write_bytes(robot_yaml("caf").replace("r\n", "r\n").encode() + b"description: caf\xe9\n")
    line = one_line_error(cli("robots", "list", "--robots-dir", str(tmp_path)))
    assert "latin1.yaml: malformed YAML" in line
    (tmp_path / "latin1.yaml").unlink()
    (tmp_path / "nan.yaml").write_text(robot_yaml("nan_robot").replace("[0.0, -0.6, 0.0]", "[.nan, -0.6, 0.0]"))
    line = one_line_error(cli("robots", "list", "--robots-dir", str(tmp_path)))
    assert "nan.yaml: base.pos_m.0: input should be a finite number" in line


# -- output: one wording, one shape, readable numbers ---------------------------------------------------

def test_infeasible_reads_no_in_reach_and_allocate(tmp_path, cli):
    (tmp_path / "far.yaml").write_text(robot_yaml("far", pos=(3.0, 0.0, 0.0), yaw=180))
    reach = cli("reach", "peg_in_hole", "--robots-dir", str(tmp_path), "--robots", "far,panda")
    alloc = cli("allocate", "peg_in_hole", "--robots-dir", str(tmp_path), "--robots", "far,panda")
    for result in (reach, alloc):
        assert result.exit_code == 0, result.output
        far_row = next(ln for ln in result.stdout.splitlines() if "│ far" in ln)
        panda_row = next(ln for ln in result.stdout.splitlines() if "panda" in ln and "│" in ln)
        assert re.search(r"│ no\s+│", far_row) and re.search(r"│ yes\s+│", panda_row)
        assert "NO" not in result.stdout


def test_target_pose_has_one_shape_in_reach_and_allocate_json(cli):
    reach = json.loads(cli("reach", "peg_in_hole", "--target-pose", "0.02,0,0.1,30", "--json").stdout)
    alloc = json.loads(cli("allocate", "peg_in_hole", "--target-pose", "0.02,0,0.1,30", "--json").stdout)
    assert reach["target_pose"] == alloc["target_pose"]
    assert alloc["target_pose"]["pos_m"] == pytest.approx([0.02, 0.0, 0.1])
    assert alloc["target_pose"]["yaw_deg"] == pytest.approx(30.0)


def test_reasons_never_print_a_value_equal_to_the_limit_it_exceeds():
    from agile_robosuite.ik import IKOptions
    from agile_robosuite.verdict import path_verdict

    opts = IKOptions()
    q = np.zeros((3, 2))
    q[2, 0] = 0.3504  # just past max_joint_step_rad = 0.35
    manip = np.array([0.1, 0.1, 0.0009999])  # just under min_manipulability = 1e-3
    feasible, reasons = path_verdict("arm", ["j1", "j2"], np.full(2, -3.0), np.full(2, 3.0), q, np.zeros(3),
                                     np.zeros(3), manip, opts)
    assert not feasible
    jump = next(r for r in reasons if "jumps" in r)
    assert "jumps by 0.3504 rad at step 2 (> 0.35 rad" in jump
    sing = next(r for r in reasons if "singularity" in r)
    value, limit = re.search(r"manipulability (\S+) < (\S+)", sing).groups()
    assert float(value) < float(limit) and value != limit


def test_small_scores_print_distinctly(cli):
    # The baseline's scores are small: on main the score column printed 0.1 for every robot.
    doc = json.loads(cli("allocate", "peg_in_hole", "--evaluator", "baseline", "--json").stdout)
    table = cli("allocate", "peg_in_hole", "--evaluator", "baseline").stdout
    scores = {r["name"]: r["score"] for r in doc["robots"]}
    assert len(set(scores.values())) == 3
    cells = {}
    for ln in table.splitlines():
        parts = [p.strip() for p in ln.split("│")]
        if len(parts) > 3 and parts[1].lstrip("★") in scores:
            cells[parts[1].lstrip("★")] = parts[3]
    assert len(set(cells.values())) == 3, cells
    for name, text in cells.items():
        assert float(text) == pytest.approx(scores[name], rel=1e-4)


def test_assign_plot_labels_each_task_with_the_plan_robot():
    from agile_core.cell import Cell
    from agile_core.plotting import figure

    cell = Cell()
    runs = [cell.run(t) for t in ("peg_in_hole", "screwing", "connector_insertion")]
    plan = cell.assign(runs, capacity=1)
    assigned = {e.task: e.robot for e in plan.plan}
    assert len(set(assigned.values())) == 3  # capacity 1: three tasks, three robots
    fig = figure(runs, assigned)
    try:
        for row, run in zip(np.asarray(fig.axes).reshape(len(runs), 2), runs):
            robot = assigned[run.report.task]
            for ax in row:
                assert f"assigned: {robot}" in ax.get_title()
            solid = [ln.get_label() for ln in row[0].get_lines() if ln.get_linestyle() == "-"]
            assert solid == [robot]
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_ten_robots_get_ten_distinct_colours_and_the_first_keep_theirs():
    import matplotlib

    from agile_core.colors import COLORS

    assert len(set(COLORS)) == len(COLORS) >= 10
    tab10 = [tuple(round(255 * c) for c in rgb) for rgb in matplotlib.colormaps["tab10"].colors]
    assert COLORS[:10] == tab10  # the first six, as plots and recordings showed them before, and four more


def test_allocation_json_example_in_docs_is_current(cli):
    doc = json.loads(cli("allocate", "peg_in_hole", "--json").stdout)
    text = (PROJECT / "docs" / "allocation.md").read_text()
    example = re.search(r"## JSON.*?```json\n(.*?)```", text, re.S).group(1)
    panda = next(r for r in doc["robots"] if r["name"] == "panda")
    assert f'"score": {panda["score"]:.1f}' in example
    assert '"target_pose": {"pos_m": [0.0, 0.0, 0.1], "yaw_deg": 0.0}' in example
    assert "elapsed_ms" not in example.split("--timings")[0]
    assert set(re.findall(r'"(\w+)":', example)) >= set(doc) - {"localization_mm"}
    table = re.search(r"```console\n\$ \.venv/bin/agile allocate peg_in_hole\n(.*?)```", text, re.S).group(1)
    from agile_core.cli.allocate import score_texts

    for r, text in zip(doc["robots"], score_texts([r["score"] for r in doc["robots"]])):
        assert re.search(rf"{r['name']}\s+│ yes\s+│ {re.escape(text)}\s", table), (r["name"], r["score"], table)


# -- nothing lost: output files are complete or absent --------------------------------------------------

def test_atomic_output_leaves_nothing_on_error(tmp_path):
    from agile_core.atomic import atomic_output

    target = tmp_path / "out.png"
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            Path(tmp).write_bytes(b"half a figure")
            raise RuntimeError("disk full")
    assert list(tmp_path.iterdir()) == []
    target.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(target) as tmp:
            Path(tmp).write_bytes(b"new, half")
            raise KeyboardInterrupt
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"] and target.read_bytes() == b"old"
    with atomic_output(target) as tmp:
        Path(tmp).write_bytes(b"new")
    assert target.read_bytes() == b"new" and oct(target.stat().st_mode & 0o777) != "0o600"


def _start_record(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*AGILE, "allocate", "peg_in_hole", "screwing", "connector_insertion", *extra],
                            cwd=PROJECT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait_for_temp(folder: Path, proc: subprocess.Popen, timeout: float = 240) -> Path:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        tmps = list(folder.glob(".*.tmp"))
        if tmps:
            return tmps[0]
        if proc.poll() is not None:
            pytest.fail(f"finished before writing: {proc.stderr.read()[-2000:]}")
        time.sleep(0.005)
    proc.kill()
    pytest.fail("no temporary output file appeared")


def test_a_ctrl_c_in_the_middle_of_a_recording_leaves_nothing_and_no_writer_behind(tmp_path, monkeypatch):
    """The race the interrupted-recording test below hit twice in CI (a `.cell.rrd.*.tmp` left behind): rerun's
    file sink wrote on a thread of its own that an interrupt could outlive. The recording now goes to memory and
    is written on this thread: no rerun file sink is ever opened, and an interrupt leaves nothing."""
    import rerun as rr

    from agile_core import recording
    from agile_core.cell import Cell

    opened = []
    monkeypatch.setattr(rr.RecordingStream, "save", lambda self, *a, **k: opened.append(a))
    real = recording._record

    def record_then_interrupt(rr_, rec, *args):
        real(rr_, rec, *args)
        raise KeyboardInterrupt

    monkeypatch.setattr(recording, "_record", record_then_interrupt)
    run = Cell().run("peg_in_hole")
    with pytest.raises(KeyboardInterrupt):
        recording.record_runs([run], tmp_path / "cell.rrd", meshes=False)
    time.sleep(0.2)  # a writer left running would create its file by now
    assert list(tmp_path.iterdir()) == [] and opened == []


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_record_leaves_no_file_and_no_temporary(tmp_path, sig):
    out = tmp_path / "cell.rrd"
    proc = _start_record(out, "--record", str(out))
    _wait_for_temp(tmp_path, proc)
    proc.send_signal(sig)
    proc.wait(timeout=120)
    if proc.returncode == 0:  # the signal came after the last write (a race the machine's load decides):
        assert [p.name for p in tmp_path.iterdir()] == [out.name], "a finished recording left a temporary"
        return
    assert list(tmp_path.iterdir()) == [], "an interrupted recording left a file behind"


@pytest.mark.slow
def test_killed_record_never_leaves_a_partial_file(tmp_path):
    out = tmp_path / "cell.rrd"
    proc = _start_record(out, "--record", str(out))
    tmp = _wait_for_temp(tmp_path, proc)
    time.sleep(0.2)  # mid-write
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert not out.exists(), "SIGKILL left a partial recording under the final name"
    assert [p.name for p in tmp_path.iterdir()] in ([tmp.name], [])  # only the hidden temporary, if any


@pytest.mark.slow
def test_killed_plot_is_complete_or_absent(tmp_path):
    from PIL import Image

    out = tmp_path / "cell.png"
    proc = _start_record(out, "--plot", str(out))
    _wait_for_temp(tmp_path, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    if out.exists():  # the rename may have won the race: then the file is whole
        with Image.open(out) as im:
            im.verify()
    assert not [p for p in tmp_path.iterdir() if not p.name.startswith(".") and p != out]


# -- the same answer twice ------------------------------------------------------------------------------

@pytest.mark.slow
def test_allocate_json_is_byte_identical_across_runs():
    args = ["allocate", "peg_in_hole", "screwing", "--json"]
    a, b = run_agile(*args), run_agile(*args)
    assert a.returncode == 0 and b.returncode == 0, a.stderr[-2000:]
    assert a.stdout == b.stdout
    assert "elapsed_ms" not in a.stdout
    timed = run_agile("allocate", "peg_in_hole", "--json", "--timings")
    assert json.loads(timed.stdout)["elapsed_ms"] > 0
    assign = [run_agile("allocate", "peg_in_hole", "screwing", "--assign", "--json") for _ in range(2)]
    assert assign[0].stdout == assign[1].stdout and "elapsed_ms" not in assign[0].stdout


@pytest.mark.slow
def test_validate_json_is_byte_identical_across_runs():
    args = ["validate", "peg_in_hole", "--robots", "panda,ur5e", "--runs", "1", "--json"]
    a, b = run_agile(*args), run_agile(*args)
    assert a.returncode == 0 and b.returncode == 0, a.stderr[-2000:]
    assert a.stdout == b.stdout
    assert json.loads(a.stdout)["robots"][0]["peak_contact_force_n"] is not None


# -- safe loading ---------------------------------------------------------------------------------------

SOURCE_DIRS = ["agile_core", "plugins", "benchmarks", "docs", "tests"]


def _python_sources():
    for d in SOURCE_DIRS:
        yield from (PROJECT / d).rglob("*.py")


def test_yaml_is_only_read_with_the_safe_loader():
    import ast

    for path in _python_sources():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "yaml":
                assert node.attr not in ("load", "load_all", "unsafe_load", "full_load", "Loader", "FullLoader",
                                         "UnsafeLoader"), f"{path}:{node.lineno}: yaml.{node.attr}"


def test_torch_load_always_weights_only():
    import ast

    calls = 0
    for path in _python_sources():
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "load"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "torch"):
                calls += 1
                kw = {k.arg: k.value for k in node.keywords}
                assert isinstance(kw.get("weights_only"), ast.Constant) and kw["weights_only"].value is True, (
                    f"{path}:{node.lineno}: torch.load without weights_only=True")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "load"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "np"):
                for k in node.keywords:
                    assert not (k.arg == "allow_pickle" and getattr(k.value, "value", False)), f"{path}:{node.lineno}"
    assert calls >= 1


class _Hostile:
    """Unpickling this runs a shell command (the classic malicious-pickle payload)."""

    marker = ""

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.parametrize("fmt", ["torch", "pickle"])
def test_hostile_pickle_in_place_of_a_policy_is_refused(tmp_path, cli, fmt):
    import pickle

    import torch

    marker = tmp_path / "pwned"
    _Hostile.marker = str(marker)
    evil = tmp_path / "policy.pt"
    if fmt == "torch":
        torch.save({"state_dict": _Hostile()}, evil)
    else:
        evil.write_bytes(pickle.dumps(_Hostile()))
    line = one_line_error(cli("allocate", "peg_in_hole", "--policy", str(evil)))
    assert str(evil) in line
    assert not marker.exists(), "the pickle's code ran"


def test_paths_in_a_file_resolve_inside_its_folder(tmp_path):
    from agile_core.safe_paths import resolve_inside

    owner = tmp_path / "task" / "task.yaml"
    (tmp_path / "task" / "cad").mkdir(parents=True)
    (tmp_path / "task" / "cad" / "part.stl").write_text("solid")
    (tmp_path / "secret.txt").write_text("x")
    assert resolve_inside(owner, "cad/part.stl", "geometry.mesh") == (tmp_path / "task" / "cad" / "part.stl").resolve()
    for bad in ["../secret.txt", str(tmp_path / "secret.txt"), "cad/../../secret.txt"]:
        with pytest.raises(ConfigError, match=r"task\.yaml: geometry\.mesh: .* is outside the file's folder"):
            resolve_inside(owner, bad, "geometry.mesh")
    (tmp_path / "task" / "link.stl").symlink_to(tmp_path / "secret.txt")
    with pytest.raises(ConfigError, match="outside the file's folder"):
        resolve_inside(owner, "link.stl", "geometry.mesh")
    with pytest.raises(ConfigError, match="no such file"):
        resolve_inside(owner, "cad/missing.stl", "geometry.mesh")


def test_tasks_path_pointing_nowhere_warns(tmp_path, monkeypatch, cli):
    monkeypatch.setenv("AGILE_TASKS_PATH", str(tmp_path / "nowhere"))
    result = cli("tasks", "list", "--json")
    assert result.exit_code == 0
    assert f"warning: AGILE_TASKS_PATH: folder '{tmp_path / 'nowhere'}' does not exist" in result.stderr
    assert {t["name"] for t in json.loads(result.stdout)} >= {"peg_in_hole", "screwing", "connector_insertion"}


@pytest.mark.slow
def test_learn_with_a_fixed_seed_gives_the_same_policy(tmp_path):
    # Issue 16 item 5 for `agile learn`: the same seed gives the same weights bit for bit, whatever thread
    # count the caller set (train() pins torch to one thread; two threads change a gradient's last bits).
    import torch

    from agile_learning.policy import load_policy
    from agile_learning.ppo import train
    from agile_tasks.task import AssemblyTask

    task = AssemblyTask(PROJECT / "tasks" / "peg_in_hole")
    ppo = task.spec.ppo.model_copy(update=dict(n_envs=64, frames_per_batch=2048, minibatch_size=512, epochs=4,
                                               frames=2048))
    threads = torch.get_num_threads()
    weights = []
    try:
        for n, out in ((1, tmp_path / "a"), (1, tmp_path / "b"), (2, tmp_path / "c")):
            torch.set_num_threads(n)
            train(task, ppo, out, seed=0, eval_every=0, write_nominal=False)
            weights.append(load_policy(out / "policy.pt", task.name).state_dict())
    finally:
        torch.set_num_threads(threads)
    for other in weights[1:]:
        assert all(torch.equal(weights[0][k], other[k]) for k in weights[0])
    different_seed = tmp_path / "d"
    train(task, ppo, different_seed, seed=1, eval_every=0, write_nominal=False)
    changed = load_policy(different_seed / "policy.pt", task.name).state_dict()
    assert not all(torch.equal(weights[0][k], changed[k]) for k in changed)  # the seed is what fixes it

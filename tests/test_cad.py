"""Tasks from CAD files: meshes built in code (trimesh, OCP), imported by `agile task new`, checked in MuJoCo.

The hole is ONE non-convex mesh (a block with a blind hole): MuJoCo would
collide its convex hull, which fills the hole; the decomposition must keep
it open, in the learning scene and in the physics scene, while the pin still
hits the walls when it moves sideways.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

trimesh = pytest.importorskip("trimesh")

from agile_cad.decompose import Decomposition  # noqa: E402
from agile_cad.new import new_task  # noqa: E402
from agile_cad.kind import Kind  # noqa: E402
from agile_tasks.task import AssemblyTask as _AssemblyTask  # noqa: E402


def AssemblyTask(folder):
    return _AssemblyTask(folder, {"mesh": Kind()})


# Small coacd settings: a test decomposes in a few seconds.
FAST = Decomposition(threshold=0.2, resolution=300, mcts_iterations=10, mcts_max_depth=1, mcts_nodes=3)
CLEARANCE_MM = 0.2
R_PIN_MM = 5.0
DEPTH_MM = 20.0


def block_with_hole(path: Path, r_hole_mm=R_PIN_MM + CLEARANCE_MM / 2, depth_mm=DEPTH_MM, sections=48,
                    scale=1.0) -> Path:
    """A 40 × 40 × 25 mm block with a blind round hole in its top face (z = 0), one closed mesh."""
    block = trimesh.creation.box([40.0, 40.0, 25.0])
    block.apply_translation([0.0, 0.0, -12.5])
    hole = trimesh.creation.cylinder(radius=r_hole_mm, height=depth_mm + 1.0, sections=sections)
    hole.apply_translation([0.0, 0.0, -depth_mm + (depth_mm + 1.0) / 2])
    part = block.difference(hole, engine="manifold")
    part.apply_scale(scale)
    part.export(path)
    return path


def pin(path: Path, r_mm=R_PIN_MM, length_mm=40.0, tip_z_mm=-DEPTH_MM, sections=48, scale=1.0) -> Path:
    """A round pin standing in the hole, tip at ``tip_z_mm`` (assembled placement, the usual CAD export)."""
    p = trimesh.creation.cylinder(radius=r_mm, height=length_mm, sections=sections)
    p.apply_translation([0.0, 0.0, tip_z_mm + length_mm / 2])
    p.apply_scale(scale)
    p.export(path)
    return path


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    """One task made from a block-with-hole STL and a pin OBJ (units, axis and clearance derived)."""
    d = tmp_path_factory.mktemp("cad")
    lines = []
    folder = new_task("pinhole", block_with_hole(d / "block.stl"), pin(d / "pin.obj"), tasks_dir=d / "tasks",
                      decomposition=FAST, say=lines.append)
    return AssemblyTask(folder), lines, d


def test_derived_values_are_printed_and_written(imported):
    task, lines, _ = imported
    text = "\n".join(lines)
    for word in ("units: mm (derived", "axis: [0, 0, 1]", "clearance: 0.19", "goal cloud", "env: max step"):
        assert word in text, text
    spec = yaml.safe_load((task.data_dir / "task.yaml").read_text())
    g = spec["geometry"]
    assert g["kind"] == "mesh" and g["source"]["units"] == "mm" and g["source"]["axis_cad"] == [0.0, 0.0, 1.0]
    # The 48-gon pin in the 48-gon hole: 0.2 mm across flats.
    assert g["clearance_mm"] == pytest.approx(CLEARANCE_MM, abs=0.005)
    assert g["assembled_depth_mm"] == pytest.approx(DEPTH_MM - 0.05, abs=1e-3) and g["insert_length_mm"] == pytest.approx(40.0)
    assert spec["goal_cloud"]["center_mm"][2] > 0 and spec["env"]["max_step_mm"] <= 3.0
    assert task.kind == "mesh" and len(task.geoms()) == len(g["part_hulls"]) + len(g["insert_hulls"])
    np.testing.assert_allclose(task.T_part_assembled[:3, 3], [0.0, 0.0, -(DEPTH_MM - 0.05) * 1e-3], atol=1e-6)
    # the pin rests on the hole's bottom at its CAD placement, a quarter clearance below the assembled pose
    assert g["source"]["seat_below_cad_mm"] == pytest.approx(0.0, abs=2e-3) and "seat: the part stops" in text
    assert task.seat_gap_m == pytest.approx(0.25 * g["clearance_mm"] * 1e-3, rel=1e-3, abs=2e-6)
    assert task.seat_gap_m == (g["source"]["seat_gap_mm"] + g["source"]["seat_below_cad_mm"]) * 1e-3


def _collider(task):
    from agile_core.collision import BatchCollider

    return BatchCollider(task.geoms(), 64, task.name)


def _along_axis(task, dz_m, dx_m=0.0):
    pos = np.tile(task.assembled_pos_m, (len(dz_m), 1))
    pos[:, 2] += dz_m
    pos[:, 0] += dx_m
    return pos, np.tile([1.0, 0.0, 0.0, 0.0], (len(dz_m), 1))


def test_pin_slides_out_of_a_hole_made_of_one_mesh_in_the_learning_scene(imported):
    task = imported[0]
    tol_m = task.env.collision_tolerance_mm * 1e-3
    dz = np.linspace(1e-4, 0.03, 64)  # from just above the bottom to out of the block
    d = _collider(task).min_distance_m(*_along_axis(task, dz))
    assert np.all(d >= -tol_m), d.min()


def test_the_pieces_leave_the_gap_open_not_only_the_pin(imported):
    """A convex piece of a round bore is bounded by a chord that reaches into the gap; the refinement cuts until
    the pin, moved sideways by 70 % of the radial gap in any direction, still slides out (KEEP_GAP 0.8 less the
    hull tolerance)."""
    from agile_cad.new import KEEP_GAP

    task = imported[0]
    gap_m = 0.5 * task.clearance_m
    shift_m = (KEEP_GAP - 0.1) * gap_m
    dz = np.linspace(1e-4, 0.03, 32)
    for phi in np.arange(8) * np.pi / 4:
        pos, quat = _along_axis(task, dz)
        pos[:, :2] += shift_m * np.array([np.cos(phi), np.sin(phi)])
        d = _collider(task).min_distance_m(pos, quat)
        assert np.all(d >= -0.05 * task.clearance_m), (phi, d.min())


def test_pin_collides_with_the_walls_in_the_learning_scene(imported):
    task = imported[0]
    dz = np.linspace(2e-3, 0.018, 64)  # inside the hole
    d = _collider(task).min_distance_m(*_along_axis(task, dz, dx_m=0.3e-3))  # sideways by more than the 0.1 mm gap
    assert np.all(d < -0.1e-3), d.max()


def test_the_convex_hull_of_the_one_mesh_would_fill_the_hole(imported):
    """Why the decomposition exists: MuJoCo alone collides the block's convex hull and the pin cannot leave."""
    from agile_cad.kind import mesh_geom
    from agile_core.collision import BatchCollider

    task, _, d = imported
    whole = [mesh_geom("block", "part", task.data_dir / "meshes" / "part.stl")]
    whole += [g for g in task.geoms() if g["body"] == "object"]
    dist = BatchCollider(whole, 8, "whole").min_distance_m(*_along_axis(task, np.linspace(1e-3, 0.015, 8)))
    assert np.all(dist < -1e-3)


def test_pin_fits_and_hits_the_walls_in_the_physics_scene(imported):
    import mujoco

    from agile_core.geometry import invert
    from agile_core.robots import load_robots
    from agile_physics.scene import build_scene

    task = imported[0]
    spec = load_robots()["panda"].spec
    T_flange_object = spec.tool.matrix() @ invert(task.T_object_grasp)
    scene = build_scene(spec.model_name, spec.base.matrix(), task.geoms(), np.eye(4), T_flange_object)
    mujoco.mj_forward(scene.model, scene.data)
    T_world_object = scene.T_world_site()
    T_world_part = T_world_object @ invert(task.T_part_assembled)

    def deepest(dx_m, dz_m):
        T = T_world_part.copy()
        T[:3, 3] -= T[:3, :3] @ [dx_m, 0.0, dz_m]  # the part moves, so the pin sits at (dx, 0, dz) in it
        scene.model.body_pos[scene.part_body_id] = T[:3, 3]
        scene.model.body_quat[scene.part_body_id] = _quat(T)
        mujoco.mj_forward(scene.model, scene.data)
        c = scene.data.contact[: scene.data.ncon]
        return float(-np.min(c.dist)) if scene.data.ncon else 0.0

    assert max(deepest(0.0, dz) for dz in (2e-3, 8e-3, 15e-3)) < 0.05e-3  # fits
    assert min(deepest(0.3e-3, dz) for dz in (2e-3, 8e-3, 15e-3)) > 0.1e-3  # hits the walls


def _quat(T):
    from agile_core.geometry import quat_wxyz_from_matrix

    return quat_wxyz_from_matrix(T)


def test_rerun_uses_the_cache(imported):
    _, _, d = imported
    lines = []
    new_task("pinhole", d / "block.stl", d / "pin.obj", tasks_dir=d / "tasks", decomposition=FAST, force=True,
             say=lines.append)
    assert any("from the cache" in line for line in lines), lines


@pytest.mark.slow
def test_step_files_written_by_ocp(tmp_path):
    """A block with a hole and a pin modelled with OCCT, exported as STEP, imported in millimetres."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    def write(shape, path):
        w = STEPControl_Writer()
        w.Transfer(shape, STEPControl_AsIs)
        w.Write(str(path))
        return path

    block = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, -25), 40, 40, 25).Shape()
    hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -DEPTH_MM), gp_Dir(0, 0, 1)), 5.1, 30).Shape()
    part = write(BRepAlgoAPI_Cut(block, hole).Shape(), tmp_path / "block.step")
    peg = write(BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -DEPTH_MM), gp_Dir(0, 0, 1)), 5.0, 40).Shape(),
                tmp_path / "pin.stp")
    lines = []
    folder = new_task("steppin", part, peg, tasks_dir=tmp_path / "tasks", decomposition=FAST, say=lines.append)
    g = yaml.safe_load((folder / "task.yaml").read_text())["geometry"]
    assert g["source"]["units"] == "mm"
    # True cylinders tessellated at 0.01 mm: the clearance comes out within the tessellation error.
    assert g["clearance_mm"] == pytest.approx(CLEARANCE_MM, abs=0.03)
    task = AssemblyTask(folder)
    d = _collider(task).min_distance_m(*_along_axis(task, np.linspace(1e-4, 0.03, 32)))
    assert np.all(d >= -task.env.collision_tolerance_mm * 1e-3)


@pytest.mark.slow
def test_separate_frames_with_assembled_pose_and_metres(tmp_path):
    """Insert in its own frame (tip at its origin) and both files in metres: --assembled-pose places it."""
    part = block_with_hole(tmp_path / "block.obj", scale=1e-3)
    peg = pin(tmp_path / "pin.stl", tip_z_mm=0.0, scale=1e-3)
    folder = new_task("metres", part, peg, tasks_dir=tmp_path / "tasks", assembled_pose="0,0,-0.02",
                      decomposition=FAST, say=lambda s: None)
    g = yaml.safe_load((folder / "task.yaml").read_text())["geometry"]
    assert g["source"]["units"] == "m" and g["assembled_depth_mm"] == pytest.approx(DEPTH_MM - 0.05, abs=1e-3)


# -- bad input: one line naming the file and the check, exit 1, no task folder ---------------------------
def _junk(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _flat(path: Path) -> Path:
    trimesh.Trimesh([[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0]], [[0, 1, 2], [1, 3, 2]]).export(path)
    return path


def _trapped(tmp: Path) -> tuple[Path, Path]:
    """A pin sealed in a closed cavity: it cannot leave along any direction."""
    outer = trimesh.creation.box([40.0, 40.0, 40.0])
    cavity = trimesh.creation.box([12.0, 12.0, 30.0])
    (outer.difference(cavity, engine="manifold")).export(tmp / "box.stl")
    trimesh.creation.cylinder(radius=5.0, height=28.0, sections=32).export(tmp / "caged.stl")
    return tmp / "box.stl", tmp / "caged.stl"


BAD = {
    "empty": (lambda t: (_junk(t / "e.stl", b""), pin(t / "p.stl")), "e.stl", "empty"),
    "junk": (lambda t: (_junk(t / "j.stl", bytes(range(256)) * 7), pin(t / "p.stl")), "j.stl", "not a readable STL"),
    "corrupt_obj": (lambda t: (_junk(t / "c.obj", b"v 1 2\nf 1 2 9\n"), pin(t / "p.stl")), "c.obj", "not a readable"),
    "extension": (lambda t: (_junk(t / "part.iges", b"x"), pin(t / "p.stl")), "part.iges", "unsupported extension"),
    "no_volume": (lambda t: (_flat(t / "flat.stl"), pin(t / "p.stl")), "flat.stl", "no volume"),
    "penetrates": (lambda t: (block_with_hole(t / "b.stl"), pin(t / "fat.stl", r_mm=5.6)), "fat.stl", "penetrates"),
    "trapped": (_trapped, "caged.stl", "cannot leave the part"),
    "unit_error": (lambda t: (block_with_hole(t / "b.stl"), pin(t / "p.stl")), "p.stl", "unit error"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_exit_1_and_no_folder(case, tmp_path, cli):
    make, name, check = BAD[case]
    part, insert = make(tmp_path)
    tasks = tmp_path / "tasks"
    extra = ["--units", "m"] if case == "unit_error" else []
    result = cli("task", "new", "bad", "--part", str(part), "--insert", str(insert), "--tasks-dir", str(tasks),
                 "--coacd-threshold", "0.1", *extra)
    assert result.exit_code == 1, result.output
    err = result.output.strip().splitlines()[-1]
    assert err.startswith("error: ") and name in err and check in err, result.output
    assert "Traceback" not in result.output
    assert not tasks.exists() or not [p for p in tasks.iterdir() if p.name != ".cache"]


def test_unit_error_names_the_units_that_fit(tmp_path, cli):
    part, peg = block_with_hole(tmp_path / "b.stl"), pin(tmp_path / "p.stl")
    result = cli("task", "new", "x", "--part", str(part), "--insert", str(peg), "--units", "m",
                 "--tasks-dir", str(tmp_path / "t"))
    assert result.exit_code == 1 and "pass --units mm" in result.output and "40000 mm" in result.output


def test_existing_task_is_refused_without_force(imported, cli):
    task, _, d = imported
    before = (task.data_dir / "task.yaml").read_text()
    result = cli("task", "new", "pinhole", "--part", str(d / "block.stl"), "--insert", str(d / "pin.obj"),
                 "--tasks-dir", str(d / "tasks"))
    assert result.exit_code == 1 and "exists" in result.output and "--force" in result.output
    assert (task.data_dir / "task.yaml").read_text() == before


@pytest.mark.parametrize("bad_path", ["../../etc/passwd.stl", "/etc/passwd.stl", "hulls/../../x.stl"])
def test_mesh_path_escaping_the_task_folder_is_refused(imported, tmp_path, bad_path):
    import shutil

    from agile_core.errors import ConfigError

    task = imported[0]
    copy = tmp_path / "pinhole"
    shutil.copytree(task.data_dir, copy)
    spec = yaml.safe_load((copy / "task.yaml").read_text())
    spec["geometry"]["part_hulls"][0] = bad_path
    (copy / "task.yaml").write_text(yaml.safe_dump(spec))
    with pytest.raises(ConfigError, match="escapes the task folder") as exc:
        AssemblyTask(copy).geoms()
    assert "\n" not in str(exc.value) and "task.yaml" in str(exc.value)


def test_symlink_escaping_the_task_folder_is_refused(imported, tmp_path):
    import shutil

    from agile_core.errors import ConfigError

    task = imported[0]
    copy = tmp_path / "pinhole"
    shutil.copytree(task.data_dir, copy)
    outside = tmp_path / "outside.stl"
    shutil.copyfile(copy / "hulls" / "part_000.stl", outside)
    (copy / "hulls" / "part_000.stl").unlink()
    (copy / "hulls" / "part_000.stl").symlink_to(outside)
    with pytest.raises(ConfigError, match="outside the file's folder"):
        AssemblyTask(copy).geoms()


# -- repair ----------------------------------------------------------------------------------------------
def test_duplicated_vertices_and_a_missing_face_are_repaired(tmp_path):
    from agile_cad.meshes import read_mesh

    box = trimesh.creation.box([10.0, 10.0, 10.0])
    soup = trimesh.Trimesh(box.triangles.reshape(-1, 3), np.arange(36).reshape(-1, 3), process=False)
    soup = trimesh.Trimesh(soup.vertices, soup.faces[1:], process=False)  # face by face, one triangle missing
    soup.export(tmp_path / "soup.stl")
    m = read_mesh(tmp_path / "soup.stl")
    assert m.trimesh().is_watertight and m.trimesh().volume == pytest.approx(1000.0)
    assert any("duplicate vertices" in r for r in m.repairs) and any("filled holes" in r for r in m.repairs)


def test_what_cannot_be_repaired_is_said(tmp_path):
    from agile_cad.meshes import MeshError, read_mesh

    open_box = trimesh.creation.box([10.0, 10.0, 10.0])
    keep = ~np.isclose(open_box.triangles_center[:, 2], 5.0) & ~np.isclose(open_box.triangles_center[:, 0], 5.0)
    trimesh.Trimesh(open_box.vertices, open_box.faces[keep]).export(tmp_path / "open.stl")
    with pytest.raises(MeshError, match=r"open\.stl: not a closed surface.*open edges remain"):
        read_mesh(tmp_path / "open.stl")


def test_listed_with_its_folder(imported, cli, monkeypatch):
    task = imported[0]
    monkeypatch.setenv("AGILE_TASKS_PATH", str(task.data_dir.parent))
    result = cli("tasks", "list", "--json")
    assert result.exit_code == 0, result.output
    rows = {r["name"]: r for r in __import__("json").loads(result.output)}
    assert rows["pinhole"]["data_dir"] == str(task.data_dir)


def test_the_docs_example_pair_is_two_closed_chamfered_meshes(tmp_path):
    """docs/cad.md walks through the pair docs/tools/cad_example_pair.py writes."""
    import importlib.util

    script = Path(__file__).resolve().parents[1] / "docs" / "tools" / "cad_example_pair.py"
    spec = importlib.util.spec_from_file_location("cad_example_pair", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    block_path, pin_path = mod.write_pair(tmp_path)
    block, pin_mesh = trimesh.load(block_path), trimesh.load(pin_path)
    assert block.is_watertight and pin_mesh.is_watertight
    tip = pin_mesh.vertices[np.isclose(pin_mesh.vertices[:, 2], -20.0)]
    assert np.hypot(tip[:, 0], tip[:, 1]).max() == pytest.approx(5.0 - mod.CHAMFER_MM, abs=1e-6)  # chamfered tip
    assert len(block.faces) + len(pin_mesh.faces) >= 2 * mod.TRIANGLES


@pytest.mark.parametrize("option,value", [("--assembled-pose", "0,0,nan"), ("--assembled-pose", "0,0,inf"),
                                          ("--assembled-pose", "0,0,0,0,-inf,0"), ("--clearance-mm", "inf"),
                                          ("--clearance-mm", "nan")])
def test_non_finite_numbers_are_one_line_errors(option, value, tmp_path, cli):
    part, peg = block_with_hole(tmp_path / "b.stl"), pin(tmp_path / "p.stl")
    tasks = tmp_path / "tasks"
    result = cli("task", "new", "x", "--part", str(part), "--insert", str(peg), "--tasks-dir", str(tasks),
                 option, value)
    assert result.exit_code == 1, result.output
    err = result.output.strip().splitlines()[-1]
    assert err.startswith("error: ") and option in err and "finite" in err, result.output
    assert "Traceback" not in result.output and not tasks.exists()


def test_a_task_file_with_an_infinite_clearance_is_refused(imported, tmp_path):
    from pydantic import ValidationError

    from agile_cad.kind import MeshGeometry

    g = yaml.safe_load((imported[0].data_dir / "task.yaml").read_text())["geometry"]
    MeshGeometry.model_validate(g)
    with pytest.raises(ValidationError, match="clearance_mm"):
        MeshGeometry.model_validate({**g, "clearance_mm": float("inf")})


def test_a_given_clearance_far_from_the_measured_one_is_warned(imported):
    _, _, d = imported
    lines = []
    new_task("wide", d / "block.stl", d / "pin.obj", tasks_dir=d / "tasks", clearance_mm=1.0, decomposition=FAST,
             say=lines.append)
    warned = [ln for ln in lines if ln.startswith("warning: --clearance-mm 1")]
    assert len(warned) == 1 and "measured" in warned[0], lines
    lines = []
    new_task("near", d / "block.stl", d / "pin.obj", tasks_dir=d / "tasks", clearance_mm=0.25, decomposition=FAST,
             say=lines.append)
    assert not [ln for ln in lines if ln.startswith("warning:")], lines


def test_a_name_registered_from_another_folder_is_refused(tmp_path, cli):
    part, peg = block_with_hole(tmp_path / "b.stl"), pin(tmp_path / "p.stl")
    tasks = tmp_path / "tasks"
    for extra in ([], ["--force"]):
        result = cli("task", "new", "peg_in_hole", "--part", str(part), "--insert", str(peg), "--tasks-dir", str(tasks),
                     *extra)
        assert result.exit_code == 1 and result.output.count("\n") == 1, result.output
        assert result.output.startswith("error: task name 'peg_in_hole': a task of that name is already registered "
                                        "from ") and "choose another name, e.g. peg_in_hole_2" in result.output
        assert not tasks.exists()


def test_the_registered_folder_itself_is_replaced_only_with_force(imported, cli, monkeypatch, tmp_path):
    import shutil

    task, _, d = imported
    shutil.copytree(task.data_dir, tmp_path / "tasks" / "pinhole")  # the fixture's folder stays as it is
    monkeypatch.setenv("AGILE_TASKS_PATH", str(tmp_path / "tasks"))
    args = ["task", "new", "pinhole", "--part", str(d / "block.stl"), "--insert", str(d / "pin.obj"),
            "--tasks-dir", str(tmp_path / "tasks"), "--coacd-threshold", "0.2"]
    result = cli(*args)
    assert result.exit_code == 1 and "exists; pass --force" in result.output, result.output
    result = cli(*args, "--force")
    assert result.exit_code == 0, result.output


def test_seat_distance_is_what_stops_the_insert_further_in(tmp_path):
    """Seated in a blind hole: 0; lifted 0.5 mm: 0.5 mm; in a through-hole: nothing stops it (inf)."""
    from agile_cad.fit import seat_distance_m

    def load(p):
        m = trimesh.load(p)
        m.apply_scale(1e-3)
        return m

    blind = load(block_with_hole(tmp_path / "blind.stl"))
    through = load(block_with_hole(tmp_path / "through.stl", depth_mm=30.0))
    tol = 0.25 * CLEARANCE_MM * 1e-3
    down = np.array([0.0, 0.0, -1.0])
    assert seat_distance_m(blind, load(pin(tmp_path / "seated.stl")), down, tol) == pytest.approx(0.0, abs=2e-6)
    lifted = load(pin(tmp_path / "lifted.stl", tip_z_mm=-DEPTH_MM + 0.5))
    assert seat_distance_m(blind, lifted, down, tol) == pytest.approx(0.5e-3, abs=5e-6)
    assert seat_distance_m(through, load(pin(tmp_path / "thru.stl")), down, tol) == np.inf

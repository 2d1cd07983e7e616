"""``agile task new``: from a part and an insert file to a task folder, written atomically.

Steps: read and repair both files, settle the units, place the insert,
refuse a penetrating insert, find the direction it leaves along, put the task
frames on that axis, measure the clearance, decompose the part (cached
beside the task folders, keyed by mesh hash and settings), check the hole
stays open in MuJoCo, derive the environment, write
``<tasks_dir>/.NAME.tmp-*`` and move it to ``<tasks_dir>/NAME``. Anything
that fails leaves no task folder behind.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from agile_cad import derive, fit, units as units_mod
from agile_cad.decompose import (Decomposition, Hulls, _hull, cache_key, channel, coacd_pieces,
                                 max_penetration_m, merge, refine, simplified)
from agile_cad.kind import ImportRecord, Kind, MeshGeometry
from agile_cad.meshes import STEP_SUFFIXES, MeshError, need_cad_extra, read_mesh
from agile_core.errors import ConfigError
from agile_core.locations import PROJECT_ROOT
from agile_core.task_file import load_task_spec

NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_\-]*$")
CACHE_DIR = ".cache/coacd"  # under the tasks folder, beside the task folders
IMPORT_CACHE_DIR = ".cache/import"  # the whole analysis, keyed by the files' bytes and the options
ANALYSIS_VERSION = 5  # bump when the analysis changes what it derives
CONVEX_VOLUME_RATIO = 0.995  # an insert whose volume is this close to its hull's is one convex piece
DEFAULT_ALLOW_MM = 0.05  # penetration tolerated before the clearance is known
KEEP_GAP = 0.8  # share of the radial gap the convex pieces must leave free (less their hull tolerance)
PEG_TASK = PROJECT_ROOT / "tasks" / "peg_in_hole" / "task.yaml"
PPO_FALLBACK = {"frames": 2500000, "n_envs": 256, "frames_per_batch": 16384, "minibatch_size": 2048, "epochs": 8,
                "lr": 0.001, "entropy_coeff": 0.001, "init_std": 0.2}


class _Dumper(yaml.SafeDumper):
    """Short lists of numbers on one line ([0.0, 0.0, 40.0]), like the shipped task files."""


_Dumper.add_representer(list, lambda d, v: d.represent_sequence(
    "tag:yaml.org,2002:seq", v, flow_style=bool(v) and all(isinstance(x, (int, float)) for x in v)))


def dump_yaml(doc: dict) -> str:
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False, width=110)


def parse_pose(text: str | None) -> np.ndarray | None:
    """``x,y,z[,rx,ry,rz]`` (file units; degrees, extrinsic xyz) -> (6,) or None; ValueError if malformed."""
    if text is None:
        return None
    v = np.array([float(p) for p in text.replace(" ", "").split(",")])
    if len(v) not in (3, 6):
        raise ValueError(text)
    if not np.all(np.isfinite(v)):  # float() reads nan/inf; the pose matrix would break the fit much later
        raise ValueError(text)
    return np.concatenate([v, np.zeros(6 - len(v))])


def pose_matrix(pose6: np.ndarray, scale: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", pose6[3:], degrees=True).as_matrix()
    T[:3, 3] = pose6[:3] * scale
    return T


def _ppo_budget() -> dict:
    """The shipped peg-in-hole's PPO settings: an imported task learns within the same budget."""
    try:
        return dict(yaml.safe_load(PEG_TASK.read_text())["ppo"])
    except Exception:  # noqa: BLE001 - a checkout without the shipped tasks
        return dict(PPO_FALLBACK)


def _hull_of(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h = _hull(v)
    if h is None:
        raise MeshError("the insert's convex hull has no volume")
    return h


def _decomposed(cache: Path, key: str, make: Callable[[], list]) -> tuple[list, bool]:
    """Hull pieces from the cache file ``key`` or made (and cached); (pieces, was cached)."""
    f = cache / f"{key}.npz"
    if f.is_file():
        try:
            return Hulls.load(f).pieces, True
        except Exception:  # noqa: BLE001 - a broken cache entry is rebuilt
            pass
    pieces = make()
    cache.mkdir(parents=True, exist_ok=True)
    Hulls(pieces).save(f)
    return pieces, False


def _analyse(part_file: Path, insert_file: Path, units: str, pose6, axis_given, axis: str | None,
             clearance_mm: float | None, dec: Decomposition, tasks_dir: Path, say: Callable[[str], None]) -> dict:
    """Steps 1-8 of the module docstring: everything the task folder is written from (arrays and values)."""
    # 1. Read and repair (STEP tessellated finer than the fit: a tenth of the clearance).
    step_tol_mm = (clearance_mm / 10.0) if clearance_mm else 0.01
    meshes = {}
    for what, path in (("part", part_file), ("insert", insert_file)):
        m = read_mesh(path, step_tolerance_mm=step_tol_mm)
        meshes[what] = m
        for note in m.repairs:
            say(f"repaired {path}: {note}")
    part_raw, insert_raw = meshes["part"].trimesh(), meshes["insert"].trimesh()

    # 2. Units: STEP is read in millimetres by OCCT; STL/OBJ carry none.
    ext_p, ext_i = float(np.max(part_raw.extents)), float(np.max(insert_raw.extents))
    both_step = part_file.suffix.lower() in STEP_SUFFIXES and insert_file.suffix.lower() in STEP_SUFFIXES
    units_derived = units == "auto"
    if units_derived:
        units = "mm" if both_step else units_mod.guess_units(ext_p, ext_i)
        say(f"units: {units} (derived from the size: part {ext_p:.4g}, insert {ext_i:.4g} file units"
            + ("; STEP is read in mm" if both_step else "") + ")")
    units_mod.check_units(units, part_file, ext_p, insert_file, ext_i)
    scale = units_mod.SCALE_TO_M[units]
    part_cad = part_raw.copy()
    part_cad.apply_scale(scale)
    insert_cad = insert_raw.copy()
    insert_cad.apply_scale(scale)
    if pose6 is not None:
        insert_cad.apply_transform(pose_matrix(pose6, scale))

    # 3. Penetration at the assembled pose.
    allow_m = (clearance_mm if clearance_mm else DEFAULT_ALLOW_MM) * 1e-3
    depth_m = fit.penetration_m(part_cad, insert_cad)
    if depth_m > allow_m:
        raise MeshError(f"{insert_file}: the insert penetrates the part {part_file} by {depth_m * 1e3:.3g} mm at the "
                        f"assembled pose (more than the {allow_m * 1e3:g} mm "
                        f"{'clearance' if clearance_mm else 'allowed'}); check --assembled-pose and --units")

    # 4. The direction the insert leaves along.
    if axis_given is not None:
        blocked = fit.sweep_blocked_at(part_cad, insert_cad, axis_given, allow_m)
        if blocked is not None:
            raise MeshError(f"{insert_file}: the insert cannot leave the part along --axis {axis} "
                            f"(blocked after {blocked * 1e3:.3g} mm)")
        axis_cad = axis_given
    else:
        found, tried = fit.free_direction(part_cad, insert_cad, allow_m)
        if found is None:
            detail = ", ".join(f"[{d[0]:.2g} {d[1]:.2g} {d[2]:.2g}] blocked after {s * 1e3:.3g} mm" for d, s in tried)
            raise MeshError(f"{insert_file}: the insert cannot leave the part {part_file} along any direction "
                            f"({detail}); check --assembled-pose or pass --axis")
        axis_cad = found
        say(f"axis: [{axis_cad[0]:.4g}, {axis_cad[1]:.4g}, {axis_cad[2]:.4g}] in the CAD frame "
            f"(derived: the direction the insert leaves along)")

    # 5. Task frames and the fit's clearance.
    frames = fit.task_frames(part_cad, insert_cad, axis_cad)
    part_pf = part_cad.copy()
    part_pf.apply_transform(frames.T_part_cad)
    insert_pf = insert_cad.copy()
    insert_pf.apply_transform(frames.T_part_cad)
    insert_of = insert_pf.copy()
    insert_of.apply_translation([0.0, 0.0, -frames.tip_z_m])
    depth_mm = -frames.tip_z_m * 1e3
    if not depth_mm > 0:
        raise MeshError(f"{insert_file}: the insert's tip is {-depth_mm:.3g} mm above the part's mouth at the "
                        f"assembled pose: it is not inserted; check --assembled-pose")
    measured = fit.measure_clearance_m(part_pf, insert_pf, frames.tip_z_m)
    measured_mm = None if measured is None else measured * 1e3
    if clearance_mm is None:
        if measured_mm is None or not measured_mm > 1e-4:
            raise MeshError(f"{insert_file}: could not measure a clearance between the insert and the part "
                            f"({'no gap' if measured_mm is not None else 'no wall found around the insert'}; "
                            f"CAD models often draw a fit line to line); pass --clearance-mm")
        clearance_mm = measured_mm
        say(f"clearance: {clearance_mm:.4g} mm (derived: measured between the meshes)")
    elif measured_mm is not None:
        say(f"clearance: {clearance_mm:g} mm (given; {measured_mm:.4g} mm measured between the meshes)")
        # The given value sets the tolerances and the fit; far from the geometry it is likely a typo or a unit slip.
        if measured_mm > 0 and not 0.5 <= clearance_mm / measured_mm <= 2.0:
            say(f"warning: --clearance-mm {clearance_mm:g} is {clearance_mm / measured_mm:.3g}× the measured "
                f"{measured_mm:.4g} mm; check the value (omit --clearance-mm to use the measured one)")
    clearance_mm = float(f"{clearance_mm:.4g}")
    # A seated insert touches the bottom of a blind hole; hull pieces round that corner, so the task's
    # assembled pose sits a hair above the CAD placement (a quarter of the clearance, at most 0.05 mm).
    seat_gap_m = min(0.25 * clearance_mm, 0.05) * 1e-3
    cad_depth_mm = depth_mm
    depth_mm -= seat_gap_m * 1e3
    # What stops the insert further in (a part localized too close presses it there; docs/physics.md §3a).
    seat_below_m = fit.seat_distance_m(part_cad, insert_cad, -np.asarray(axis_cad, dtype=float),
                                       0.25 * clearance_mm * 1e-3)
    say(f"seat: the part stops the insert {seat_below_m * 1e3:.2f} mm past its CAD placement (derived)"
        if np.isfinite(seat_below_m) else
        f"seat: nothing stops the insert within {fit.SEAT_SEARCH_M * 1e3:g} mm past its CAD placement "
        f"(a through fit: no seat force)")

    # 6. Convex pieces, cached beside the task folders.
    cache = tasks_dir / CACHE_DIR
    settings = dec.model_dump()
    hull_tol_m = max(0.05 * clearance_mm * 1e-3, 2e-6)
    # The pieces must leave the fit's gap open, not only the insert's own volume: a convex piece of a round
    # bore is bounded by a chord that reaches into the gap, and a bore that keeps only a sliver of it jams
    # every arm whose friction trails a tilt (docs/cad.md, step 8). The channel is widened to KEEP_GAP of the
    # radial gap the meshes really have (the smaller of the given and the measured), so the part's own
    # facets stay outside it by more than the hull tolerance and only the hulls' chords are cut away.
    gap_mm = min(clearance_mm, measured_mm) if measured_mm and measured_mm > 0 else clearance_mm
    widen_m = KEEP_GAP * 0.5 * gap_mm * 1e-3
    insert_hull = insert_of.convex_hull
    if insert_of.volume >= CONVEX_VOLUME_RATIO * insert_hull.volume:
        # One convex piece; its facets thinned where that moves the surface by less than the hull tolerance.
        v, f = simplified(np.asarray(insert_hull.vertices, dtype=float), np.asarray(insert_hull.faces), hull_tol_m)
        insert_hulls = [_hull_of(v)]
        insert_cached = True
    else:
        insert_hulls, insert_cached = _decomposed(
            cache, cache_key(insert_of.vertices, insert_of.faces, settings=settings),
            lambda: coacd_pieces(insert_of.vertices, insert_of.faces, dec))
    top_m = float(np.max(part_pf.vertices[:, 2])) + 1e-3
    tip_m = frames.tip_z_m + seat_gap_m

    def make_part():
        raw = coacd_pieces(part_pf.vertices, part_pf.faces, dec, simplify_m=hull_tol_m)
        ch = channel([(v + [0.0, 0.0, tip_m], f) for v, f in insert_hulls], tip_m, top_m, widen_m)
        z_cuts = (frames.tip_z_m + 1e-5,)
        refined, _, _ = refine(part_pf.vertices, part_pf.faces, raw, ch, hull_tol_m, dec.refine_depth, z_cuts)
        return merge(refined, ch, hull_tol_m)

    key = cache_key(part_pf.vertices, part_pf.faces, *[v for v, _ in insert_hulls],
                    settings={**settings, "hull_tol_m": hull_tol_m, "tip_m": tip_m, "widen_m": widen_m})
    t_dec = time.perf_counter()
    try:
        part_hulls, part_cached = _decomposed(cache, key, make_part)
    except ValueError as exc:
        raise MeshError(f"{part_file}: {exc}; export the part as one closed solid") from None
    say(f"decomposition: {len(part_hulls)} convex pieces of the part, {len(insert_hulls)} of the insert "
        f"({'cached' if part_cached and insert_cached else f'{time.perf_counter() - t_dec:.1f} s'}; "
        f"coacd threshold {dec.threshold:g})")

    # 7. The hole stays open: the insert's hulls along the way out against the part's.
    insert_hulls_pf = [(v + [0.0, 0.0, tip_m], f) for v, f in insert_hulls]
    pen_assembled = max_penetration_m(part_hulls, insert_hulls_pf, [0.0])
    travel = np.linspace(0.0, top_m - tip_m, 60)[1:]
    pen_path = max_penetration_m(part_hulls, insert_hulls_pf, travel)
    if pen_assembled > clearance_mm * 1e-3 or pen_path > clearance_mm * 1e-3:
        raise MeshError(
            f"{part_file}: the convex decomposition closes the hole: the insert penetrates the part's hulls by "
            f"{max(pen_assembled, pen_path) * 1e3:.3g} mm (more than the {clearance_mm:g} mm clearance); "
            f"lower the coacd threshold (--coacd-threshold) or raise the refinement depth")
    say(f"hole stays open: deepest penetration {pen_path * 1e3:.3g} mm on the way out, "
        f"{pen_assembled * 1e3:.3g} mm assembled (clearance {clearance_mm:g} mm)")

    # 8. Environment defaults.
    part_top_mm = float(np.max(part_pf.vertices[:, 2])) * 1e3
    goal = derive.goal_cloud_mm(cad_depth_mm, part_top_mm)
    part_radius_mm = float(np.max(np.linalg.norm(part_pf.vertices[:, :2], axis=1))) * 1e3
    env = derive.env_settings(clearance_mm, cad_depth_mm, goal, frames.insert_length_m * 1e3, part_radius_mm,
                              max(pen_path, pen_assembled) * 1e3)
    say(f"goal cloud: centre {goal['center_mm']} mm, half extent {goal['half_extent_mm']} mm (derived: above the part)")
    say(f"env: max step {env['max_step_mm']} mm, goal tolerance {env['goal_tolerance_mm']} mm, collision tolerance "
        f"{env['collision_tolerance_mm']} mm, {env['max_steps']} steps (derived from the clearance and depth)")

    record = ImportRecord(
        part_file=str(part_file), insert_file=str(insert_file), units=units, units_derived=units_derived,
        axis_cad=[float(f"{a:.6g}") for a in axis_cad], axis_derived=axis_given is None,
        assembled_pose=None if pose6 is None else [float(a) for a in pose6],
        clearance_measured_mm=None if measured_mm is None else float(f"{measured_mm:.4g}"),
        seat_gap_mm=float(f"{seat_gap_m * 1e3:.4g}"),
        seat_below_cad_mm=float(f"{seat_below_m * 1e3:.4g}"),
        step_tolerance_mm=step_tol_mm, decomposition=dec, hull_tolerance_mm=float(f"{hull_tol_m * 1e3:.3g}"),
        hull_penetration_mm=float(f"{pen_path * 1e3:.3g}"),
        hull_penetration_assembled_mm=float(f"{pen_assembled * 1e3:.3g}"),
        repairs=[f"{m.path.name}: {n}" for m in meshes.values() for n in m.repairs],
        T_cad_part=[[float(f"{x:.9g}") for x in row] for row in frames.T_cad_part],
    )
    return {
        "record": record.model_dump(mode="json"),
        "assembled_depth_mm": float(f"{depth_mm:.6g}"),
        "insert_length_mm": float(f"{frames.insert_length_m * 1e3:.6g}"),
        "clearance_mm": clearance_mm,
        "goal": goal,
        "env": env,
        "part_mesh": (np.asarray(part_pf.vertices), np.asarray(part_pf.faces)),
        "insert_mesh": (np.asarray(insert_of.vertices), np.asarray(insert_of.faces)),
        "part_hulls": part_hulls,
        "insert_hulls": insert_hulls,
    }


def _save_analysis(path: Path, a: dict, messages: list[str]) -> None:
    arrays = {}
    for what in ("part_mesh", "insert_mesh"):
        arrays[f"{what}_v"], arrays[f"{what}_f"] = a[what]
    for what in ("part_hulls", "insert_hulls"):
        for i, (v, f) in enumerate(a[what]):
            arrays[f"{what}_{i}_v"], arrays[f"{what}_{i}_f"] = v, f
    scalars = {k: v for k, v in a.items() if k not in ("part_mesh", "insert_mesh", "part_hulls", "insert_hulls")}
    scalars["n"] = {w: len(a[w]) for w in ("part_hulls", "insert_hulls")}
    scalars["messages"] = messages
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, info=json.dumps(scalars), **arrays)
    tmp.replace(path)


def _load_analysis(path: Path) -> tuple[dict, list[str]] | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            a = json.loads(str(z["info"]))
            for what in ("part_mesh", "insert_mesh"):
                a[what] = (z[f"{what}_v"], z[f"{what}_f"])
            for what in ("part_hulls", "insert_hulls"):
                a[what] = [(z[f"{what}_{i}_v"], z[f"{what}_{i}_f"]) for i in range(a["n"][what])]
    except Exception:  # noqa: BLE001 - a missing or broken cache entry is recomputed
        return None
    return a, a.pop("messages")


def new_task(name: str, part_file: Path, insert_file: Path, *, tasks_dir: Path | None = None, units: str = "auto",
             assembled_pose: str | None = None, axis: str | None = None, clearance_mm: float | None = None,
             force: bool = False, decomposition: Decomposition | None = None,
             say: Callable[[str], None] = print) -> Path:
    """Create the task folder ``tasks_dir/name`` from two CAD files; returns its path. Raises ConfigError."""
    need_cad_extra()
    import trimesh

    t0 = time.perf_counter()
    tasks_dir = Path(tasks_dir) if tasks_dir is not None else PROJECT_ROOT / "tasks"
    part_file, insert_file = Path(part_file), Path(insert_file)
    if not NAME_RE.match(name):
        raise ConfigError(f"task name '{name}': use letters, digits, '_' and '-', starting with a letter")
    target = tasks_dir / name
    if target.exists() and not force:
        raise ConfigError(f"{target}: task '{name}' exists; pass --force to replace it")
    if units not in ("auto", "mm", "m"):
        raise ConfigError(f"--units {units}: valid: auto, mm, m")
    try:
        pose6 = parse_pose(assembled_pose)
    except ValueError:
        raise ConfigError(f"--assembled-pose {assembled_pose}: expected x,y,z or x,y,z,rx,ry,rz, finite numbers "
                          f"(file units, degrees)") from None
    try:
        axis_given = fit.direction_from_text(axis) if axis is not None else None
    except ValueError:
        raise ConfigError(f"--axis {axis}: expected +x, -y, z … or three numbers ax,ay,az") from None
    if clearance_mm is not None and not (clearance_mm > 0 and np.isfinite(clearance_mm)):
        raise ConfigError(f"--clearance-mm {clearance_mm:g}: must be a finite number > 0 (mm)")
    dec = decomposition or Decomposition()

    # 1-8, or all of it from the cache when the same files are imported with the same options.
    h = hashlib.sha256()
    for f in (part_file, insert_file):
        try:
            h.update(f.read_bytes())
        except OSError:
            pass  # read_mesh names the file
    options = {"units": units, "pose": None if pose6 is None else list(pose6), "axis": axis,
               "clearance_mm": clearance_mm, "decomposition": dec.model_dump(), "version": ANALYSIS_VERSION,
               "suffixes": [part_file.suffix.lower(), insert_file.suffix.lower()]}
    h.update(json.dumps(options, sort_keys=True).encode())
    cache_file = tasks_dir / IMPORT_CACHE_DIR / f"{h.hexdigest()[:24]}.npz"
    cached = _load_analysis(cache_file) if cache_file.is_file() else None
    if cached is not None:
        a, messages = cached
        for m in messages:
            say(m)
        say(f"(derived values and hulls from the cache {cache_file}: same files, same options)")
    else:
        messages = []

        def say_and_keep(m: str) -> None:
            messages.append(m)
            say(m)

        a = _analyse(part_file, insert_file, units, pose6, axis_given, axis, clearance_mm, dec, tasks_dir,
                     say_and_keep)
        _save_analysis(cache_file, a, messages)

    # 9. Write a temporary folder, then move it into place.
    tasks_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}.tmp-", dir=tasks_dir))
    try:
        (tmp / "cad").mkdir()
        (tmp / "meshes").mkdir()
        (tmp / "hulls").mkdir()
        cad_part = f"cad/part{part_file.suffix.lower()}"
        cad_insert = f"cad/insert{insert_file.suffix.lower()}"
        shutil.copyfile(part_file, tmp / cad_part)
        shutil.copyfile(insert_file, tmp / cad_insert)
        trimesh.Trimesh(*a["part_mesh"], process=False).export(tmp / "meshes" / "part.stl")
        trimesh.Trimesh(*a["insert_mesh"], process=False).export(tmp / "meshes" / "insert.stl")
        files = {}
        for what, pieces in (("part", a["part_hulls"]), ("insert", a["insert_hulls"])):
            files[what] = []
            for i, (v, f) in enumerate(pieces):
                rel = f"hulls/{what}_{i:03d}.stl"
                trimesh.Trimesh(v, f, process=False).export(tmp / rel)
                files[what].append(rel)
        geometry = MeshGeometry(
            kind="mesh", part_mesh="meshes/part.stl", insert_mesh="meshes/insert.stl",
            part_hulls=files["part"], insert_hulls=files["insert"],
            assembled_depth_mm=a["assembled_depth_mm"], insert_length_mm=a["insert_length_mm"],
            clearance_mm=a["clearance_mm"], source=ImportRecord.model_validate(a["record"]),
        )
        doc = {
            "name": name,
            "description": f"{insert_file.name} into {part_file.name}, {a['clearance_mm']:g} mm clearance, "
                           f"{a['assembled_depth_mm']:.3g} mm deep (agile task new)",
            "geometry": geometry.model_dump(mode="json"),
            "goal_cloud": a["goal"],
            "env": a["env"],
            "ppo": _ppo_budget(),
        }
        header = (f"# Made by `agile task new` from {part_file.name} and {insert_file.name}; derived values are\n"
                  f"# marked in geometry.source. Edit goal_cloud/env/ppo here; to change the import, re-run\n"
                  f"# `agile task new {name} ... --force` with --units/--axis/--assembled-pose/--clearance-mm.\n")
        (tmp / "task.yaml").write_text(header + dump_yaml(doc))
        load_task_spec(tmp / "task.yaml", {Kind.name: Kind()})  # what `agile learn` will read back
        old = None
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{name}.old-", dir=tasks_dir))
            old.rmdir()
            target.rename(old)
        tmp.rename(target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    say(f"wrote {target} ({time.perf_counter() - t0:.1f} s)")
    return target

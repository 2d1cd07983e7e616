"""Rerun recordings of allocations: geometry, paths, robots, beliefs, G, the choice.

One timeline, ``step``: the tasks play one after the other (each task's
entities are cleared when the next starts), so scrubbing shows the part, the
insertion object on its nominal path, every robot following it, the AIF
belief grids and G growing step by step. Open with ``rerun FILE.rrd``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from agile_core.atomic import atomic_output
from agile_core.colors import COLORS
from agile_core.interfaces import RobotVisuals
from agile_core.plotting import step_beliefs, step_scores

GAP_STEPS = 5  # empty steps between two tasks on the timeline


def _xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    q = np.asarray(quat_wxyz, dtype=float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _log_geoms(rr, rec, entity: str, geoms: list[dict], color, static: bool = False) -> None:
    """Task primitives (MuJoCo size semantics) under ``entity``, in its body frame."""
    for g in geoms:
        path = f"{entity}/{g['name']}"
        size = np.asarray(g["size_m"], dtype=float)
        center = [g.get("pos_m", [0, 0, 0])]
        quat = [_xyzw(g.get("quat_wxyz", [1, 0, 0, 0]))]
        kind = g["type"]
        if kind == "box":
            rec.log(path, rr.Boxes3D(half_sizes=[size[:3]], centers=center, quaternions=quat, colors=[color],
                                     fill_mode="solid"), static=static)
        elif kind == "cylinder":
            rec.log(path, rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=center, quaternions=quat,
                                         colors=[color], fill_mode="solid"), static=static)
        elif kind == "capsule":
            rec.log(path, rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=center,
                                        quaternions=quat, colors=[color]), static=static)
        elif kind == "sphere":
            rec.log(path, rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=center, colors=[color],
                                          fill_mode="solid"), static=static)
        elif kind == "mesh":  # an STL/OBJ in the geom frame, placed by the geom pose
            rec.log(path, rr.Asset3D(path=g["mesh_file"], albedo_factor=[c / 255 for c in color] + [1.0]),
                    static=static)
            rec.log(path, rr.Transform3D(translation=center[0], quaternion=quat[0]), static=static)


def _robot_visuals(model):
    """(geometry names, mesh files, placements function) or None if the model has none."""
    return model.visual_meshes() if isinstance(model, RobotVisuals) else None


def record_runs(runs: Sequence, path: Path, *, meshes: bool = True, assigned: dict | None = None) -> None:
    """Write ``runs`` (``agile_core.cell.TaskRun``) to ``path`` (.rrd), atomically.

    ``assigned`` {task: robot} (``--assign``): the decision log names the plan's robot for each task.
    """
    import rerun as rr

    with atomic_output(Path(path)) as tmp:
        rec = rr.RecordingStream("agile", make_default=False, make_thread_default=False)
        # Into memory, then written to tmp here: rerun's file sink (save()) writes on a thread of its own, which
        # an interrupt can outlive, re-creating the temporary the interrupted output had removed (CI, twice).
        stream = rr.binary_stream(recording=rec)
        try:
            _record(rr, rec, runs, meshes, assigned)
            data = stream.read(flush=True) or b""
        finally:
            rec.disconnect()
        Path(tmp).write_bytes(data)


def _record(rr, rec, runs: Sequence, meshes: bool, assigned: dict | None) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.send_blueprint(_blueprint(runs))

    # Robots are the cell's: log their meshes once, move them every step.
    robots: dict[str, tuple] = {}
    for run in runs:
        for robot, model in zip(run.robots, run.models):
            robots.setdefault(robot.spec.name, (robot, model))
    mesh_sets = {}
    for i, (name, (robot, model)) in enumerate(robots.items()):
        vis = _robot_visuals(model) if meshes else None
        if vis is not None and len(vis.names):
            mesh_sets[name] = vis
            shapes = getattr(vis, "shapes", None) or [None] * len(vis.names)
            for geom_name, mesh_file, shape in zip(vis.names, vis.mesh_paths, shapes):
                entity = f"world/robots/{name}/links/{geom_name}"
                if mesh_file:
                    rec.log(entity, rr.Asset3D(path=mesh_file), static=True)
                elif shape is not None:
                    _log_geoms(rr, rec, entity, [{**shape, "name": "shape"}], (170, 170, 180), static=True)
        base = robot.spec.base.matrix()
        rec.log(f"world/robots/{name}/base", rr.Transform3D(translation=base[:3, 3], mat3x3=base[:3, :3]),
                static=True)

    offset = 0
    for i_run, run in enumerate(runs):
        task = run.report.task
        n = len(run.nominal_world)
        root = f"world/{task}"
        rec.set_time("step", sequence=offset)
        T = run.T_world_part
        rec.log(f"{root}/part", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
        geoms = run.task.geoms()
        _log_geoms(rr, rec, f"{root}/part", [g for g in geoms if g["body"] == "part"], (150, 150, 160))
        _log_geoms(rr, rec, f"{root}/object/shape", [g for g in geoms if g["body"] == "object"], (230, 180, 40))
        rec.log(f"{root}/nominal_path", rr.LineStrips3D([run.nominal_world.positions_m], colors=[(255, 255, 255)],
                                                        radii=[0.0005]))
        for i, (robot, rpath) in enumerate(zip(run.robots, run.paths)):
            name = robot.spec.name
            color = COLORS[i % len(COLORS)]
            if rpath is not None:
                rec.log(f"{root}/robots/{name}/tool_path",
                        rr.LineStrips3D([rpath.T_world_object[:, :3, 3]], colors=[color], radii=[0.0004],
                                        labels=[name]))
        for k in range(n):
            rec.set_time("step", sequence=offset + k)
            rec.log(f"{root}/object", rr.Transform3D(translation=run.nominal_world.positions_m[k],
                                                     quaternion=rr.Quaternion(xyzw=_xyzw(run.nominal_world.quats_wxyz[k]))))
            for robot, model, rpath in zip(run.robots, run.models, run.paths):
                name = robot.spec.name
                if rpath is None:
                    continue
                rec.log(f"{root}/robots/{name}/tcp", rr.Points3D([rpath.T_world_object[k, :3, 3]], radii=[0.002]))
                for j, joint in enumerate(model.joint_names):
                    rec.log(f"joints/{task}/{name}/{joint}", rr.Scalars(float(rpath.q[k, j])))
                if name in mesh_sets:
                    placements = mesh_sets[name].placements(rpath.q[k])  # (n_geoms, 4, 4) world
                    for geom_name, P in zip(mesh_sets[name].names, placements):
                        rec.log(f"world/robots/{name}/links/{geom_name}",
                                rr.Transform3D(translation=P[:3, 3], mat3x3=P[:3, :3]))
        _log_evaluation(rr, rec, run, offset)
        rec.set_time("step", sequence=offset + n - 1)
        text = _choice_text(run.report)
        if assigned is not None:
            text = f"{task}: assigned {assigned.get(task) or 'nobody'} (joint plan); " + text
        rec.log("log", rr.TextLog(text, level="INFO"))
        if i_run < len(runs) - 1:  # the last task stays on screen at the end of the timeline
            rec.set_time("step", sequence=offset + n + GAP_STEPS - 1)
            rec.log(root, rr.Clear(recursive=True))
        offset += n + GAP_STEPS


def _blueprint(runs):
    """Cell in 3D beside G over time, the belief grids and the decisions."""
    import rerun.blueprint as rrb

    names = list(dict.fromkeys(r.spec.name for run in runs for r in run.robots))
    # The parts are millimetre-sized in a metre-sized cell: a second view looks at the first part up close.
    p_part = runs[0].T_world_part[:3, 3] if runs else np.zeros(3)
    close_up = rrb.EyeControls3D(position=p_part + [0.08, -0.08, 0.06], look_target=p_part, eye_up=[0, 0, 1])
    beliefs = [rrb.Spatial2DView(origin=f"/aif/{n}/plane{p}", name=f"{n} belief, plane {p}")
               for n in names for p in range(2)]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial3DView(origin="/world", name="cell"),
                    rrb.Spatial3DView(origin="/world", name="part close-up", eye_controls=close_up),
                ),
                rrb.TextLogView(origin="/log", name="allocations"),
                row_shares=[4, 1],
            ),
            rrb.Vertical(
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="/G", name="G (cumulative) per robot"),
                    rrb.TimeSeriesView(origin="/G_step", name="G per step and plane"),
                    rrb.TimeSeriesView(origin="/joints", name="joint angles (rad)"),
                ),
                rrb.Grid(*beliefs, grid_columns=2),
                row_shares=[2, 3],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _choice_text(report) -> str:
    """The choice line and every robot's figures (P(best) only from evaluators that give one)."""
    label = "G" if report.evaluator == "aif" else "score"
    parts = []
    for r in report.robots:
        if not r.feasible:
            parts.append(f"{r.name}: infeasible ({'; '.join(r.reasons)})")
            continue
        figures = [f"{label}={r.score:.4g}"]
        if r.probability is not None:
            figures.append(f"P(best)={r.probability:.3f}")
        if r.dx_mm is not None:
            figures.append(f"Δx={r.dx_mm:.4f} mm")
        parts.append(f"{r.name}: {' '.join(figures)}")
    return report.choice_line() + " — " + ", ".join(parts)


def _log_evaluation(rr, rec, run, offset: int) -> None:
    """G per robot over the path and, for the AIF, the belief grids per plane."""
    task = run.report.task
    for robot, g in step_scores(run).items():  # (n_planes, n_steps - 1)
        cumulative = np.cumsum(g.sum(axis=0))
        for k in range(g.shape[1]):
            rec.set_time("step", sequence=offset + k + 1)
            rec.log(f"G/{task}/{robot}", rr.Scalars(float(cumulative[k])))
            for p in range(g.shape[0]):
                rec.log(f"G_step/{task}/{robot}/plane{p}", rr.Scalars(float(g[p, k])))
    for robot, grids in step_beliefs(run).items():  # (n_planes, n_steps - 1, N, N)
        for k in range(grids.shape[1]):
            rec.set_time("step", sequence=offset + k + 1)
            for p in range(grids.shape[0]):
                img = grids[p, k][::-1]  # row 0 at the top in an image, v up in the plane
                img = (255 * img / max(float(img.max()), 1e-300)).astype(np.uint8)
                rec.log(f"aif/{robot}/plane{p}", rr.Image(img))

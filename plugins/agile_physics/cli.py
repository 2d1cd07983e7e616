"""``agile simulate`` and ``agile validate``: thin wrappers over agile_physics.simulate / .validate."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from agile_core.cli.common import (ExecutorOpt, JsonOpt, RayAddressOpt, RobotsDirOpt, WorkersOpt, echo_json,
                                   print_table, robots_dirs)
from agile_core.deviation import DEFAULT_LOCALIZATION_MM, DEFAULT_MODEL


def _fmt(v, spec: str = ".4g") -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def _options(localization_mm: float, joint_friction: str, repeatability_scale: float):
    from agile_physics.simulate import PhysicsOptions

    return PhysicsOptions(localization_mm=localization_mm, joint_friction=joint_friction,
                          repeatability_scale=repeatability_scale)


LocOpt = typer.Option(DEFAULT_LOCALIZATION_MM, "--localization-mm",
                      help="σ per axis of the cell's part localization error (3-D camera), mm: drawn by the physics and "
                           "counted by the evaluator's physical Δx model")
FricOpt = typer.Option("robosuite", "--joint-friction", help="robosuite (keep its joint friction loss) | none")
RepOpt = typer.Option(1.0, "--repeatability-scale", help="multiply every robot's YAML repeatability (0 = perfect)")
TargetOpt = typer.Option(None, "--target-pose", help="measured part pose x,y,z[,yaw_deg] (default 0,0,0.1)")
NominalOpt = typer.Option(None, "--nominal", help="a nominal path .npz (part frame) instead of the task's trained one")


def _load_nominal(path: Optional[Path]):
    if path is None:
        return None
    from agile_core.errors import UsageError
    from agile_core.interfaces import NominalPath

    if not path.is_file():
        raise UsageError(f"--nominal '{path}': no such file; pass a .npz written by NominalPath.save")
    try:
        nominal = NominalPath.load(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the user's to fix
        raise UsageError(f"--nominal '{path}': not a nominal path file ({type(exc).__name__}: {exc})") from None
    if nominal.frame != "part":
        raise UsageError(f"--nominal '{path}': path is in frame '{nominal.frame}', expected 'part'")
    return nominal


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def simulate_cmd(
        task: str = typer.Argument(..., help="task name (see `agile tasks list`)"),
        robot: str = typer.Option(..., "--robot", help="robot name (see `agile robots list`)"),
        runs: int = typer.Option(5, "--runs", min=1, help="Monte Carlo runs"),
        seed: int = typer.Option(0, "--seed", help="seed of the error draws"),
        target_pose: Optional[str] = TargetOpt,
        localization_mm: float = LocOpt,
        joint_friction: str = FricOpt,
        repeatability_scale: float = RepOpt,
        nominal: Optional[Path] = NominalOpt,
        robots_dir: Optional[list[Path]] = RobotsDirOpt,
        json_out: bool = JsonOpt,
        per_run: bool = typer.Option(False, "--per-run", help="with --json: include every run's measurements"),
    ):
        """Execute TASK with one robot in MuJoCo under impedance control; report contact forces (medians)."""
        from agile_core.cell import Cell
        from agile_core.robot_context import target_pose_matrix
        from agile_physics.simulate import simulate_robot

        options = _options(localization_mm, joint_friction, repeatability_scale)
        cell = Cell(robots=robot, robots_dir=robots_dirs(robots_dir))
        loaded = cell.robots[0]
        task_obj = cell.registry.task(task)
        sim = simulate_robot(task_obj, loaded.spec, cell.model(loaded), target_pose_matrix(target_pose),
                             runs=runs, seed=seed, options=options, nominal=_load_nominal(nominal))
        s = sim.summary()
        if per_run:
            s["per_run"] = [r.as_dict() for r in sim.runs]
        if json_out:
            echo_json(s)
            return
        if not sim.feasible:
            typer.echo(f"{robot} cannot execute {task}: infeasible ({'; '.join(sim.reasons)}); not simulated")
            return
        rows = [[k, _fmt(v)] for k, v in s.items() if k not in ("reasons", "per_run")]
        print_table(f"physics: {task} by {robot}", ["figure", "value"], rows)
        for r in sim.runs:
            if r.status != "ok":
                typer.echo(f"run seed {r.seed}: {r.status}: {r.reason}")

    @app.command("validate")
    def validate_cmd(
        task: str = typer.Argument(..., help="task name"),
        robots: Optional[str] = typer.Option(None, "--robots", help="comma-separated robot names (default: all)"),
        runs: int = typer.Option(5, "--runs", min=1, help="Monte Carlo runs per robot"),
        seed: int = typer.Option(0, "--seed"),
        evaluator: str = typer.Option("aif", "--evaluator", help="aif | baseline | threshold (or a plugin's)"),
        realization: str = typer.Option(DEFAULT_MODEL, "--realization",
                                        help="the evaluator's Δx model: physical | paper | configuration"),
        target_pose: Optional[str] = TargetOpt,
        localization_mm: float = LocOpt,
        joint_friction: str = FricOpt,
        repeatability_scale: float = RepOpt,
        nominal: Optional[Path] = NominalOpt,
        robots_dir: Optional[list[Path]] = RobotsDirOpt,
        executor: str = ExecutorOpt,
        ray_address: Optional[str] = RayAddressOpt,
        workers: Optional[int] = WorkersOpt,
        json_out: bool = JsonOpt,
    ):
        """Score every robot, simulate it, and test whether the evaluator's ranking predicts the physics."""
        from agile_core.cell import Cell, chosen_text
        from agile_core.executor import make_executor
        from agile_physics.validate import RANK_METRIC, validate, warm_worker

        options = _options(localization_mm, joint_friction, repeatability_scale)
        cell = Cell(robots=robots, robots_dir=robots_dirs(robots_dir), localization_mm=localization_mm)
        with make_executor(executor, workers=workers, ray_address=ray_address, warmup=warm_worker) as ex:
            v = validate(cell, task, evaluator=evaluator, realization=realization, target_pose=target_pose,
                         runs=runs, seed=seed, options=options, nominal=_load_nominal(nominal), executor=ex)
        d = v.as_dict()
        if json_out:
            echo_json(d)
            return
        cols = ["robot", "feasible", "score", "rank", "probability", "success", RANK_METRIC, "rank_phys", "win_rate",
                "peak_N", "touched"]
        rows = [[r["robot"], _fmt(r["feasible"]), _fmt(r["score"], ".4g"), _fmt(r["rank_evaluator"]),
                 _fmt(r["probability"], ".3f"), _fmt(r["success_rate"], ".2f"), _fmt(r[RANK_METRIC]),
                 _fmt(r["rank_physics"]), _fmt(r["win_rate"], ".3f"), _fmt(r["peak_contact_force_n"]),
                 f"{r['touched_runs']}/{r['runs']}"] for r in d["robots"]]
        print_table(f"validate {task}: {evaluator} ({realization}) vs physics ({runs} runs each)", cols, rows)
        tau = "-" if v.kendall_tau is None else f"{v.kendall_tau:+.2f}"
        if v.kendall_tau_interval is not None:
            tau += " (95 % over the runs: {:+.2f} to {:+.2f})".format(*v.kendall_tau_interval)
        tv = "-" if v.tv_distance is None else f"{v.tv_distance:.3f}"
        typer.echo(f"chosen: {chosen_text(v.chosen, v.near_tie)}  "
                   f"physics best: {', '.join(v.physics_best_tied) or '-'}  "
                   f"Kendall tau-b: {tau}  TV(probability, win_rate): {tv}  verdict: {v.verdict}"
                   + (f" ({v.note})" if v.note else ""))

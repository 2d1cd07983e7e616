"""``agile allocate`` and ``agile demo``."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Optional

import typer

from agile_core.cli.common import JsonOpt, RobotsDirOpt, echo_json, print_table
from agile_core.errors import UsageError


def _check_writable(path: Optional[Path], suffix: str, flag: str) -> None:
    """Fail before the work, not after: the folder must exist and be writable."""
    if path is None:
        return
    if path.suffix != suffix:
        raise UsageError(f"{flag} {path}: expected a '{suffix}' file name")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"{flag} {path}: folder '{folder}' does not exist; create it first")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"{flag} {path}: not writable")


def parse_options(items: Optional[list[str]]) -> dict:
    """``["threshold=150", "inner=aif"]`` -> {"threshold": 150, "inner": "aif"} (values read as YAML scalars)."""
    import yaml

    options = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--evaluator-option '{item}': expected KEY=VALUE, e.g. threshold=150")
        options[key.strip()] = yaml.safe_load(value)
    return options


def _fmt(v, spec: str) -> str:
    return "—" if v is None else format(v, spec)


def print_allocation(report) -> None:
    rows = []
    for r in report.robots:
        mark = "★" if r.name == report.chosen else ""
        rows.append([
            f"{mark}{r.name}", "yes" if r.feasible else "no", _fmt(r.score, ".1f"), _fmt(r.probability, ".3f"),
            _fmt(r.dx_mm, ".4f"), "; ".join(r.reasons),
        ])
    pose = ", ".join(f"{v:g}" for v in report.target_pose)
    print_table(
        report.task,
        ["robot", "feasible", "G" if report.evaluator == "aif" else "score", "σ(−G)", "Δx mm", "reasons"],
        rows,
        caption=f"evaluator {report.evaluator} · part at ({pose}) · Δx model {report.realization}"
        + (f" + {report.localization_mm:g} mm part localization" if report.localization_mm else ""),
    )
    typer.echo(f"{report.task}: " + (f"chosen {report.chosen}" if report.chosen else "no robot can do this task"))


def _write_outputs(runs, record: Optional[Path], plot: Optional[Path]) -> None:
    if record is not None:
        from agile_core.recording import record_runs

        record_runs(runs, record)
        typer.echo(f"recording: {record}", err=True)
    if plot is not None:
        from agile_core.plotting import plot_runs

        plot_runs(runs, plot)
        typer.echo(f"plot: {plot}", err=True)


def register(app: typer.Typer) -> None:
    @app.command("allocate")
    def allocate_cmd(
        tasks: list[str] = typer.Argument(..., help="task names (see `agile tasks list`)"),
        robots: Optional[str] = typer.Option(None, "--robots", help="comma-separated robot names (default: all)"),
        robots_dir: Optional[list[Path]] = RobotsDirOpt,
        evaluator: str = typer.Option("aif", "--evaluator", help="aif | baseline | threshold (or a plugin's)"),
        evaluator_option: Optional[list[str]] = typer.Option(
            None, "--evaluator-option", "-o", help="KEY=VALUE passed to the evaluator (repeatable), e.g. threshold=150"
        ),
        target_pose: Optional[str] = typer.Option(None, "--target-pose", help="measured part pose x,y,z[,yaw_deg]"),
        realization: str = typer.Option("static", "--realization", help="Δx model: static (paper) | configuration"),
        localization_mm: float = typer.Option(
            0.0, "--localization-mm", help="error of the measured part pose, added to each robot's in Δx (0 = paper)"
        ),
        policy: Optional[Path] = typer.Option(None, "--policy", help="policy file to roll out instead of the shipped nominal path (one task)"),
        assign: bool = typer.Option(False, "--assign", help="assign the tasks jointly to the cell's robots"),
        capacity: int = typer.Option(1, "--capacity", min=1, help="with --assign: tasks one robot may take"),
        record: Optional[Path] = typer.Option(None, "--record", help="write a rerun recording (.rrd)"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="write a G-over-path figure (.png)"),
        json_out: bool = JsonOpt,
    ) -> None:
        """Choose the best robot for each task (paper eq. 11) and explain why."""
        from agile_core.cell import Cell

        _check_writable(record, ".rrd", "--record")
        _check_writable(plot, ".png", "--plot")
        if policy is not None and len(tasks) != 1:
            raise UsageError(f"--policy {policy}: a policy belongs to one task, got {len(tasks)} tasks")
        cell = Cell(robots, robots_dir or [])
        options = parse_options(evaluator_option)
        runs = [cell.run(t, evaluator=evaluator, evaluator_options=options, target_pose=target_pose,
                         realization=realization, policy=policy, localization_mm=localization_mm)
                for t in tasks]
        _write_outputs(runs, record, plot)
        if assign:
            result = cell.assign(runs, capacity)
            if json_out:
                echo_json(result.model_dump())
                return
            for run in runs:
                print_allocation(run.report)
            print_table(
                f"assignment (each robot ≤ {capacity} task{'s' if capacity > 1 else ''})",
                ["task", "robot", "score", "individual best", "its score"],
                [[e.task, e.robot or "—", _fmt(e.score, ".4g"), e.individual_best or "—",
                  _fmt(e.individual_best_score, ".4g")] for e in result.plan],
            )
            typer.echo(f"total score {result.total_score:.6g} (individual bests {result.individual_total_score:.6g})")
            return
        reports = [r.report for r in runs]
        if json_out:
            echo_json(reports[0].model_dump() if len(reports) == 1 else [r.model_dump() for r in reports])
            return
        for r in reports:
            print_allocation(r)

    @app.command("demo")
    def demo_cmd(
        out: Path = typer.Option(Path("out"), "--out", help="folder for demo.rrd and demo.png"),
        evaluator: str = typer.Option("aif", "--evaluator"),
    ) -> None:
        """All shipped tasks × the cell's robots with the shipped policies: tables, recording, plot, summary."""
        from agile_core.cell import Cell

        t0 = time.perf_counter()
        out.mkdir(parents=True, exist_ok=True)
        cell = Cell()
        runs = [cell.run(t, evaluator=evaluator) for t in sorted(cell.registry.tasks)]
        if not runs:
            raise UsageError("no tasks registered; is the 'tasks' plugin loaded? see `agile plugins list`")
        for run in runs:
            print_allocation(run.report)
        _write_outputs(runs, out / "demo.rrd", out / "demo.png")
        summary = ", ".join(f"{r.report.task} → {r.report.chosen or 'nobody'}" for r in runs)
        typer.echo(f"summary: {summary}  ({time.perf_counter() - t0:.1f} s)")

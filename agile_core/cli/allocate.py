"""``agile allocate`` and ``agile demo``."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from agile_core.cli.common import (ExecutorOpt, JsonOpt, RayAddressOpt, RobotsDirOpt, WorkersOpt, echo_json, print_table,
                                   yes_no)
from agile_core.deviation import DEFAULT_LOCALIZATION_MM, DEFAULT_MODEL
from agile_core.errors import UsageError, shown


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


MAX_OPTION_CHARS = 200  # an evaluator option is a number, a word or a flag


def parse_options(items: Optional[list[str]]) -> dict:
    """``["threshold=150", "inner=aif"]`` -> {"threshold": 150, "inner": "aif"} (values read as YAML scalars).

    A value must be one scalar (number, string, true/false, null): anything else (a list, a mapping,
    an alias, text the YAML reader rejects) is a usage error naming the option.
    """
    import yaml

    options = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        item_text = shown(item)
        if not sep or not key.strip():
            raise UsageError(f"--evaluator-option '{item_text}': expected KEY=VALUE, e.g. threshold=150")
        key = key.strip()
        if not key.isidentifier():
            raise UsageError(f"--evaluator-option '{item_text}': key '{shown(key, 40)}' is not an option name "
                             "(letters, digits, _), e.g. threshold=150")
        if key in options:
            raise UsageError(f"--evaluator-option {key}: given twice; give each option once")
        if len(value) > MAX_OPTION_CHARS:
            raise UsageError(f"--evaluator-option {key}: value of {len(value)} characters is longer than "
                             f"{MAX_OPTION_CHARS}; an option is one number, word or flag")
        try:
            parsed = yaml.safe_load(value) if value.strip() else value
        except (yaml.YAMLError, ValueError, OverflowError, RecursionError):
            parsed = value  # not YAML: the plain text, checked by the evaluator's option types
        if isinstance(parsed, (list, dict, set, tuple)):
            raise UsageError(f"--evaluator-option {key}={shown(value, 40)}: expected one value (a number, word or "
                             f"true/false), got a {type(parsed).__name__}")
        if isinstance(parsed, float) and not np.isfinite(parsed):
            raise UsageError(f"--evaluator-option {key}={shown(value, 40)}: must be a finite number")
        if not isinstance(parsed, (str, int, float, bool, type(None))):  # e.g. a YAML date
            parsed = value
        options[key] = parsed
    return options


def _fmt(v, spec: str) -> str:
    return "—" if v is None else format(v, spec)


def score_texts(values: list[float | None], min_digits: int = 5, max_digits: int = 12) -> list[str]:
    """Scores as text with the fewest significant digits (>= min_digits) that keep different scores different."""
    finite = [v for v in values if v is not None]
    digits = min_digits
    while digits < max_digits:
        texts = {v: format(v, f"#.{digits}g") for v in finite}
        if len(set(texts.values())) == len(set(finite)):
            break
        digits += 1
    # '#g' keeps trailing zeros (0.10000 is not 0.1 rounded); a bare trailing point ("13611.") says nothing.
    return ["—" if v is None else format(v, f"#.{digits}g").removesuffix(".") for v in values]


def print_allocation(report) -> None:
    rows = []
    scores = score_texts([r.score for r in report.robots])
    for r, score in zip(report.robots, scores):
        mark = "★" if r.name == report.chosen else ""
        rows.append([
            f"{mark}{r.name}", yes_no(r.feasible), score, _fmt(r.probability, ".3f"),
            _fmt(r.dx_mm, ".4f"), "; ".join(r.reasons),
        ])
    pos, yaw = report.target_pose.pos_m, report.target_pose.yaw_deg
    pose = ", ".join(f"{v:g}" for v in [*pos, yaw])
    print_table(
        report.task,
        ["robot", "feasible", "G" if report.evaluator == "aif" else "score", "P(best)", "Δx mm", "reasons"],
        rows,
        caption=f"evaluator {report.evaluator} · part at ({pose}) · Δx model {report.realization}"
        + (f" + {report.localization_mm:g} mm part localization" if report.localization_mm else ""),
    )
    typer.echo(report.choice_line())


def _write_outputs(runs, record: Optional[Path], plot: Optional[Path], assigned: Optional[dict] = None) -> None:
    if record is not None:
        from agile_core.recording import record_runs

        record_runs(runs, record, assigned=assigned)
        typer.echo(f"recording: {record}", err=True)
    if plot is not None:
        from agile_core.plotting import plot_runs

        plot_runs(runs, plot, assigned=assigned)
        typer.echo(f"plot: {plot}", err=True)


def report_json(report, timings: bool) -> dict:
    """An AllocationReport or AssignmentReport as JSON data; wall-clock figures only with ``timings``.

    Without them, identical inputs give byte-identical output.
    """
    if timings:
        return report.model_dump()
    if hasattr(report, "allocations"):
        return report.model_dump(exclude={"allocations": {"__all__": {"elapsed_ms"}}})
    return report.model_dump(exclude={"elapsed_ms"})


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
        realization: str = typer.Option(
            DEFAULT_MODEL, "--realization",
            help="Δx model: physical (default: localization, repeatability, joint friction, posture) | "
                 "paper (eqs. 4-6; alias static) | configuration"),
        localization_mm: float = typer.Option(
            DEFAULT_LOCALIZATION_MM, "--localization-mm",
            help="the cell's part-localization error, 1 σ per axis, mm (physical model; the physics check's default)"
        ),
        policy: Optional[Path] = typer.Option(None, "--policy", help="policy file to roll out instead of the shipped nominal path (one task)"),
        assign: bool = typer.Option(False, "--assign", help="assign the tasks jointly to the cell's robots"),
        capacity: Optional[int] = typer.Option(
            None, "--capacity", min=1, help="with --assign: tasks one robot may take (default 1)"
        ),
        record: Optional[Path] = typer.Option(None, "--record", help="write a rerun recording (.rrd)"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="write a G-over-path figure (.png)"),
        executor: str = ExecutorOpt,
        ray_address: Optional[str] = RayAddressOpt,
        workers: Optional[int] = WorkersOpt,
        json_out: bool = JsonOpt,
        timings: bool = typer.Option(False, "--timings", help="with --json: include elapsed_ms (wall clock; "
                                     "without it the JSON is the same byte for byte on every run)"),
    ) -> None:
        """Choose the best robot for each task (paper eq. 11) and explain why."""
        from agile_core.cell import Cell, run_many
        from agile_core.executor import make_executor

        if capacity is not None and not assign:
            raise UsageError(f"--capacity {capacity}: only applies to a joint assignment; add --assign, "
                             "or drop --capacity")
        capacity = 1 if capacity is None else capacity
        twice = sorted({t for t in tasks if tasks.count(t) > 1})
        if twice:  # one task is one allocation: a second copy would compete with itself for the robots
            raise UsageError(f"task '{shown(twice[0])}' is named more than once; name each task once")
        _check_writable(record, ".rrd", "--record")
        _check_writable(plot, ".png", "--plot")
        if policy is not None and len(tasks) != 1:
            raise UsageError(f"--policy {policy}: a policy belongs to one task, got {len(tasks)} tasks")
        cell = Cell(robots, robots_dir or [])
        options = parse_options(evaluator_option)
        with make_executor(executor, workers=workers, ray_address=ray_address) as ex:
            runs = run_many(cell, tasks, ex, evaluator=evaluator, evaluator_options=options, target_pose=target_pose,
                            realization=realization, policy=policy, localization_mm=localization_mm)
        if assign:
            result = cell.assign(runs, capacity)
            _write_outputs(runs, record, plot, assigned={e.task: e.robot for e in result.plan})
            if json_out:
                echo_json(report_json(result, timings))
                return
            for run in runs:
                print_allocation(run.report)
            texts = score_texts([v for e in result.plan for v in (e.score, e.individual_best_score)])
            print_table(
                f"assignment (each robot ≤ {capacity} task{'s' if capacity > 1 else ''})",
                ["task", "robot", "score", "individual best", "its score"],
                [[e.task, e.robot or "—", texts[2 * i], e.individual_best or "—", texts[2 * i + 1]]
                 for i, e in enumerate(result.plan)],
            )
            for e in result.plan:
                if e.unassigned_reason:
                    typer.echo(f"{e.task}: unassigned — {e.unassigned_reason}")
            typer.echo(f"total score {result.total_score:.6g} (individual bests {result.individual_total_score:.6g})")
            return
        _write_outputs(runs, record, plot)
        reports = [r.report for r in runs]
        if json_out:
            docs = [report_json(r, timings) for r in reports]
            echo_json(docs[0] if len(docs) == 1 else docs)
            return
        for r in reports:
            print_allocation(r)

    @app.command("demo")
    def demo_cmd(
        out: Path = typer.Option(Path("out"), "--out", help="folder for demo.rrd and demo.png"),
        evaluator: str = typer.Option("aif", "--evaluator"),
        executor: str = ExecutorOpt,
        ray_address: Optional[str] = RayAddressOpt,
        workers: Optional[int] = WorkersOpt,
    ) -> None:
        """All shipped tasks × the cell's robots with the shipped policies: tables, recording, plot, summary."""
        from agile_core.cell import Cell, chosen_text, run_many
        from agile_core.executor import make_executor

        t0 = time.perf_counter()
        out.mkdir(parents=True, exist_ok=True)
        cell = Cell()
        with make_executor(executor, workers=workers, ray_address=ray_address) as ex:
            runs = run_many(cell, sorted(cell.registry.tasks), ex, evaluator=evaluator)
        if not runs:
            raise UsageError("no tasks registered; is the 'tasks' plugin loaded? see `agile plugins list`")
        for run in runs:
            print_allocation(run.report)
        _write_outputs(runs, out / "demo.rrd", out / "demo.png")
        summary = ", ".join(f"{r.report.task} → {chosen_text(r.report.chosen, r.report.near_tie)}" for r in runs)
        typer.echo(f"summary: {summary}  ({time.perf_counter() - t0:.1f} s)")

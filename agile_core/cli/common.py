"""Options and output helpers shared by the sub-commands."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table

JsonOpt = typer.Option(False, "--json", help="Print machine-readable JSON instead of a table.")
RobotsDirOpt = typer.Option(
    None, "--robots-dir", help="Extra folder of robot YAML files (repeatable).", exists=False, file_okay=False
)

ExecutorOpt = typer.Option("local", "--executor", help="local (in-process) | process (one worker per core) | ray")
RayAddressOpt = typer.Option(None, "--ray-address", help="with --executor ray: HOST:PORT of `ray start --head` "
                             "(default: $RAY_ADDRESS, else a local Ray)")
WorkersOpt = typer.Option(None, "--workers", min=1, help="with --executor process/ray (local Ray): workers (default: cores)")

def _console() -> Console:
    # Not a terminal (pipes, CI, tests): don't squeeze tables into 80 columns.
    return Console(width=None if sys.stdout.isatty() else 200)


def echo_json(obj: Any) -> None:
    typer.echo(json.dumps(obj, indent=2, default=str))


def print_table(title: str, columns: list[str], rows: list[list[Any]], caption: str | None = None) -> None:
    table = Table(title=title, caption=caption)
    for c in columns:
        table.add_column(c, overflow="fold")
    for r in rows:
        table.add_row(*[("" if v is None else str(v)) for v in r])
    _console().print(table)


def yes_no(flag: bool) -> str:
    """The one wording of a yes/no column in every table (reach, allocate, validate, simulate)."""
    return "yes" if flag else "no"


def robots_dirs(values: Optional[list[Path]]) -> list[Path]:
    return list(values or [])

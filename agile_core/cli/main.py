"""The ``agile`` command line: thin wrappers over agile_core functions.

Errors an AgileError describes are printed as one line on stderr (exit 1,
usage errors exit 2), never as a traceback.
"""

from __future__ import annotations

import importlib
import sys

import typer
import typer.core

from agile_core.errors import AgileError, UsageError

# Sub-command modules, each exposing ``register(app)``; keep the list short and flat.
COMMAND_MODULES = [
    "agile_core.cli.listing",
    "agile_core.cli.allocate",
    "agile_core.cli.reach",
]


class _AgileGroup(typer.core.TyperGroup):
    def invoke(self, ctx):
        from agile_core.registry import default_registry

        for warning in default_registry().host.warnings:  # a mistyped AGILE_LOAD_PLUGINS or AGILE_PLUGINS_PATH
            typer.echo(f"warning: {warning}", err=True)
        try:
            return super().invoke(ctx)
        except UsageError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2) from None
        except AgileError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(1) from None


def build_app() -> typer.Typer:
    app = typer.Typer(
        cls=_AgileGroup,
        help="Learn robot assembly tasks and assign each to the robot that will do it best.",
        no_args_is_help=True,
        pretty_exceptions_enable=False,
        add_completion=False,
    )
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(app)
    from agile_core.registry import default_registry

    default_registry().host.call_each("agile_register_commands", app=app)
    return app


def main() -> None:
    try:
        build_app()()
    except AgileError as exc:  # raised while building the app (e.g. a plugin error)
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(1)

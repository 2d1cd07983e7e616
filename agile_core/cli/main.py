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


try:  # typer >= 0.22 vendors click
    from typer._click import exceptions as _click_exc
except ImportError:  # pragma: no cover - an older typer on plain click
    from click import exceptions as _click_exc  # type: ignore[no-redef]


class _AgileGroup(typer.core.TyperGroup):
    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        """Click's own usage errors (a bad option value, a missing argument) as one line too, exit 2."""
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except _click_exc.NoArgsIsHelpError as exc:
            exc.show()
            sys.exit(2)
        except _click_exc.ClickException as exc:
            where = f" (see `{exc.ctx.command_path} --help`)" if getattr(exc, "ctx", None) is not None else ""
            message = " ".join(exc.format_message().split())
            typer.echo(f"error: {message}{where}", err=True)
            sys.exit(exc.exit_code)
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)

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

"""``agile plugins list``, ``agile robots list``, ``agile schema``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from agile_core.cli.common import JsonOpt, RobotsDirOpt, echo_json, print_table
from agile_core.errors import UsageError


def register(app: typer.Typer) -> None:
    plugins = typer.Typer(help="Inspect loaded plugins.", no_args_is_help=True)
    robots = typer.Typer(help="Inspect the robots of the cell (drop-in YAML files).", no_args_is_help=True)
    app.add_typer(plugins, name="plugins")
    app.add_typer(robots, name="robots")
    tasks = typer.Typer(help="Inspect the registered assembly tasks.", no_args_is_help=True)
    app.add_typer(tasks, name="tasks")

    @tasks.command("list")
    def tasks_list(json_out: bool = JsonOpt) -> None:
        """Every task: name, the plugin that registered it, its data folder."""
        from agile_core.registry import default_registry

        reg = default_registry()
        rows = [
            {"name": name, "plugin": reg.task_plugin[name], "data_dir": str(t.data_dir),
             "description": _description(t)}
            for name, t in sorted(reg.tasks.items())
        ]
        if json_out:
            echo_json(rows)
            return
        print_table("tasks", ["name", "plugin", "data", "description"],
                    [[r["name"], r["plugin"], r["data_dir"], r["description"]] for r in rows])

    @plugins.command("list")
    def plugins_list(json_out: bool = JsonOpt) -> None:
        """Every plugin: name, version, where it came from, the hooks it implements."""
        from agile_core.registry import default_registry

        reg = default_registry()
        items = [
            {"name": i.name, "version": i.version, "source": i.source, "origin": i.origin, "hooks": i.hooks}
            for i in reg.host.infos.values()
        ]
        failures = [{"name": f.name, "source": f.source, "stage": f.stage, "error": f.error} for f in reg.failures]
        if json_out:
            echo_json({"plugins": items, "failures": failures, "warnings": list(reg.host.warnings)})
            return
        print_table(
            "plugins",
            ["name", "version", "source", "origin", "hooks (agile_…)"],
            [[i.name, i.version, i.source, i.origin, ", ".join(h.removeprefix("agile_") for h in i.hooks)]
             for i in reg.host.infos.values()],
        )
        for f in reg.failures:
            typer.echo(f"warning: {f}", err=True)

    @robots.command("list")
    def robots_list(json_out: bool = JsonOpt, robots_dir: Optional[list[Path]] = RobotsDirOpt) -> None:
        """Robots found in robots/, AGILE_ROBOTS_PATH and --robots-dir."""
        from agile_core.registry import default_registry
        from agile_core.robots import load_robots

        loaded = load_robots(robots_dir or [], default_registry().model_names())
        rows = [{**r.spec.model_dump(), "source": str(r.source)} for r in loaded.values()]
        if json_out:
            echo_json(rows)
            return
        print_table(
            "robots",
            ["name", "model", "stiffness N/m", "repeatability ± mm", "source"],
            [[r["name"], r["model"], f"{r['stiffness_n_per_m']:g}", f"{r['repeatability_mm']:g}", r["source"]] for r in rows],
        )

    schemas = ("robot", "task")

    @app.command("schema")
    def schema(kind: str = typer.Argument(..., help=f"one of: {', '.join(schemas)}")) -> None:
        """Print the JSON Schema of a user-written file kind (task: with every registered task kind)."""
        from agile_core.errors import UnknownNameError
        from agile_core.registry import default_registry

        if kind == "robot":
            from agile_core.robot_spec import RobotSpec

            doc = RobotSpec.model_json_schema()
        elif kind == "task":
            from agile_core.task_file import task_json_schema

            doc = task_json_schema(default_registry().kinds)
        else:
            raise UsageError(str(UnknownNameError.of("schema", kind, schemas)))
        typer.echo(json.dumps(doc, indent=2))


def _description(task) -> str:
    """A task's description; a broken task.yaml shows its error instead of hiding the task."""
    from agile_core.errors import AgileError

    try:
        return str(task.description)
    except AgileError as exc:
        return f"(broken: {exc})"

"""``agile task new``: thin typer wrapper over :func:`agile_cad.new.new_task`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from agile_core.locations import PROJECT_ROOT


def _refuse_registered_name(name: str, target: Path) -> None:
    """A name another folder already registers would give two tasks one name, and only one of them is loaded."""
    from agile_core.errors import ConfigError
    from agile_core.registry import default_registry

    reg = default_registry()
    task = reg.tasks.get(name)
    if task is None:
        return
    where = getattr(task, "data_dir", None)
    if where is not None and Path(where).resolve() == target.resolve():
        return  # the same folder: replaced with --force, refused without it (new_task says which)
    taken = set(reg.tasks)
    other = next(f"{name}_{i}" for i in range(2, len(taken) + 3) if f"{name}_{i}" not in taken)
    source = f"from {where}" if where is not None else f"by plugin '{reg.task_plugin[name]}'"
    raise ConfigError(f"task name '{name}': a task of that name is already registered {source}; "
                      f"choose another name, e.g. {other}")


def register(app: typer.Typer) -> None:
    task = typer.Typer(help="Make assembly tasks from CAD files.", no_args_is_help=True)
    app.add_typer(task, name="task")

    @task.command("new")
    def task_new(
        name: str = typer.Argument(..., help="Task name (the folder's name)."),
        part: Path = typer.Option(..., "--part", help="The receiving part: .step/.stp, .stl or .obj."),
        insert: Path = typer.Option(..., "--insert", help="The insertion object: .step/.stp, .stl or .obj."),
        units: str = typer.Option("auto", "--units", help="Units of STL/OBJ files: mm, m or auto (from the size)."),
        tasks_dir: Optional[Path] = typer.Option(
            None, "--tasks-dir", help="Folder to write the task into (default tasks/; add it to AGILE_TASKS_PATH)."),
        assembled_pose: Optional[str] = typer.Option(
            None, "--assembled-pose", help="Insert pose in the part's frame, x,y,z[,rx,ry,rz] (file units, degrees); "
                                           "default: the files are in their assembled placement."),
        axis: Optional[str] = typer.Option(
            None, "--axis", help="Direction the insert leaves along in the CAD frame (+z, -x, or ax,ay,az); "
                                 "default: derived."),
        clearance_mm: Optional[float] = typer.Option(
            None, "--clearance-mm", help="Diametral clearance of the fit; default: measured between the meshes."),
        coacd_threshold: float = typer.Option(0.05, "--coacd-threshold", help="coacd concavity threshold."),
        force: bool = typer.Option(False, "--force", help="Replace an existing task folder of that name."),
    ) -> None:
        """Create a task folder from a part and an insert file: then `agile learn NAME` and the rest work."""
        from agile_cad.decompose import Decomposition
        from agile_cad.new import new_task
        from agile_core.errors import ConfigError

        if not 0 < coacd_threshold <= 1:
            raise ConfigError(f"--coacd-threshold {coacd_threshold:g}: must be in (0, 1]")
        _refuse_registered_name(name, (tasks_dir if tasks_dir is not None else PROJECT_ROOT / "tasks") / name)
        target = new_task(name, part, insert, tasks_dir=tasks_dir, units=units, assembled_pose=assembled_pose,
                          axis=axis, clearance_mm=clearance_mm, force=force,
                          decomposition=Decomposition(threshold=coacd_threshold), say=typer.echo)
        hint = "" if tasks_dir is None else f"AGILE_TASKS_PATH={target.parent} "
        typer.echo(f"next: {hint}agile learn {name} && {hint}agile check-policy {name}")

"""Task plugin: the task kinds peg_in_hole, screwing and connector_insertion, and the task folders under tasks/.

Every folder ``tasks/<name>/`` with a ``task.yaml`` becomes a task named after
the folder (``AGILE_TASKS_PATH``, os.pathsep-separated, adds more folders of
task folders). The YAML is only read when the task is used, so one broken
file cannot hide the other tasks.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from agile_core.errors import AgileWarning
from agile_core.hookspecs import hookimpl
from agile_core.locations import PROJECT_ROOT

TASKS_ENV = "AGILE_TASKS_PATH"


def task_dirs() -> list[Path]:
    roots = [PROJECT_ROOT / "tasks"] + [Path(p) for p in os.environ.get(TASKS_ENV, "").split(os.pathsep) if p]
    out, seen = [], set()
    for i, root in enumerate(roots):
        key = root.resolve()
        if key in seen:  # tasks/ named again in the path: the same folders, not duplicates to warn about
            continue
        seen.add(key)
        found = sorted(d for d in root.iterdir() if (d / "task.yaml").is_file()) if root.is_dir() else []
        if i > 0 and not found:  # a folder the user named that gives no task is a mistake, not a default
            what = "does not exist" if not root.exists() else "has no task folders (<name>/task.yaml)"
            warnings.warn(AgileWarning(f"{TASKS_ENV}: folder '{root}' {what}; no tasks loaded from it"), stacklevel=2)
        out += found
    return out


@hookimpl
def agile_register_task_kinds(register):
    from agile_tasks.kinds import KINDS

    for kind in KINDS:
        register(kind)


@hookimpl
def agile_register_tasks(register, kinds):
    from agile_tasks.task import AssemblyTask

    first: dict[str, Path] = {}
    for d in task_dirs():
        if d.name in first:  # the first folder wins, like PATH; say so, or edits to this one seem ignored
            warnings.warn(AgileWarning(f"{TASKS_ENV}: task folder '{d}' is not loaded: task '{d.name}' is already loaded "
                                       f"from '{first[d.name]}'; rename one of the folders"), stacklevel=2)
            continue
        first[d.name] = d
        register(AssemblyTask(d, kinds))

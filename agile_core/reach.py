"""``agile reach``: can each robot of the cell follow a task's shipped path at a part pose?"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np

from agile_core.registry import Registry, default_registry
from agile_core.robot_context import ReachResult, reach_nominal, target_pose_matrix
from agile_core.robots import load_robots, select_robots


def reach(
    task_name: str,
    robots: str | None = None,
    robots_dir: Iterable[Path] = (),
    target_pose: str | np.ndarray | None = None,
    registry: Registry | None = None,
    spin_free: bool | None = None,
) -> ReachResult:
    """``agile reach``: the task's shipped nominal path for the chosen robots (``"a,b"``, None = all).

    ``spin_free`` None = the task's ``spins_tool``.
    """
    registry = registry or default_registry()
    task = registry.task(task_name)
    loaded = load_robots(list(robots_dir), registry.model_names())
    chosen = select_robots(loaded, robots)
    T_world_part = target_pose_matrix(target_pose)
    spin = bool(task.spins_tool) if spin_free is None else spin_free
    return reach_nominal(task.nominal_path(), task.T_object_grasp, chosen, T_world_part, registry, spin_free=spin)

"""``agile reach TASK``: per robot, whether the task's path is feasible at the part pose."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from agile_core.cli.common import JsonOpt, RobotsDirOpt, echo_json, print_table, yes_no


def register(app: typer.Typer) -> None:
    @app.command("reach")
    def reach_cmd(
        task: str = typer.Argument(..., help="task name (see `agile tasks list`)"),
        robots: Optional[str] = typer.Option(None, "--robots", help="comma-separated robot names (default: all)"),
        robots_dir: Optional[list[Path]] = RobotsDirOpt,
        target_pose: Optional[str] = typer.Option(
            None, "--target-pose", help="part pose in the cell: x,y,z[,yaw_deg] (m, deg); default 0,0,0.1"
        ),
        tool_spin: Optional[bool] = typer.Option(
            None,
            "--tool-spin/--no-tool-spin",
            help="the tool turns the object about its axis (screwdriver), the arm only holds it; default: on for screwing tasks",
        ),
        json_out: bool = JsonOpt,
    ) -> None:
        """IK of the task's nominal path for each robot: feasibility, worst residual, min manipulability, reasons."""
        from agile_core.reach import reach

        doc = reach(task, robots, robots_dir or [], target_pose, spin_free=tool_spin).to_dict()
        if json_out:
            echo_json(doc)
            return
        pos, yaw = doc["target_pose"]["pos_m"], doc["target_pose"]["yaw_deg"]
        print_table(
            f"reach: {doc['task']} at part pose ({pos[0]:g}, {pos[1]:g}, {pos[2]:g}) m, yaw {yaw:g} deg, "
            f"{doc['path_points']} path points" + (", tool spins the object" if doc["spin_free"] else ""),
            ["robot", "model", "feasible", "max residual mm", "min manipulability", "reasons"],
            [
                [
                    r["name"],
                    r["model"],
                    yes_no(r["feasible"]),
                    f"{r['max_residual_mm']:.4f}",
                    f"{r['min_manipulability']:.4f}",
                    "; ".join(r["reasons"]) or "-",
                ]
                for r in doc["robots"]
            ],
        )

"""Allocate the shipped tasks from Python (see docs/allocation.md)."""

from agile_core import Cell, allocate

report = allocate("peg_in_hole")
print(f"peg_in_hole -> {report.chosen}")
for robot in report.robots:
    print(f"  {robot.name:6s} feasible={robot.feasible} G={robot.score:.1f} dx={robot.dx_mm:.4f} mm")

plan = allocate(["peg_in_hole", "screwing", "connector_insertion"], assign_capacity=1)
print("joint plan:", ", ".join(f"{e.task} -> {e.robot}" for e in plan.plan))

cell = Cell(robots=["panda", "iiwa"])
run = cell.run("screwing", target_pose="0.05,0,0.1,30")
print(f"screwing at a rotated part -> {run.report.chosen} ({run.report.path_points} path points)")

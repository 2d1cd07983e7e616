"""What an allocation reports: pydantic models shared by the CLI, the API and JSON output."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field


class RobotReport(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str
    model: str
    feasible: bool
    score: float | None = Field(description="evaluator score (G for aif); lower is better")
    probability: float | None = Field(description="P(this robot gives the best outcome) over the feasible robots")
    dx_mm: float | None = Field(description="worst force-normalized displacement error along the path (eqs. 4–6)")
    max_residual_mm: float | None = Field(default=None, description="worst IK position residual")
    min_manipulability: float | None = None
    reasons: list[str] = Field(default_factory=list)
    breakdown: dict[str, Any] = Field(default_factory=dict)
    source: str = Field(default="", description="robot YAML file")


class TargetPose(BaseModel):
    """Where the part is, in the same shape in ``agile allocate --json`` and ``agile reach --json``."""

    model_config = ConfigDict(extra="forbid")

    pos_m: list[float] = Field(description="part position x, y, z in the cell frame (m)")
    yaw_deg: float = Field(description="part yaw about the cell z axis (deg)")


class AllocationReport(BaseModel):
    """One task's allocation: every candidate robot and the chosen one (None if no robot can do it)."""

    model_config = ConfigDict(extra="forbid")

    task: str
    evaluator: str
    chosen: str | None
    near_tie: list[str] = Field(default_factory=list, description="other robots whose P(best) is at least 1/1.5 of the "
                                "chosen one's (60 : 40 or closer): the evaluator cannot tell them apart from it")
    robots: list[RobotReport]
    target_pose: TargetPose = Field(description="measured part pose: pos_m (x, y, z in m), yaw_deg")
    realization: str = Field(description="Δx model: static (paper) or configuration")
    localization_mm: float = Field(default=0.0, description="part-localization error added to every robot's (0 = paper)")
    policy_sha256: str = ""
    path_points: int = 0
    elapsed_ms: float = Field(default=0.0, description="wall-clock time of the allocation; only in "
                              "`agile allocate --json --timings`, so that the default JSON is reproducible")

    def choice_line(self) -> str:
        """'peg_in_hole: chosen panda — a near-tie with ur5e (P(best) panda 0.427, ur5e 0.421): …' (one line)."""
        if self.chosen is None:
            return f"{self.task}: no robot can do this task"
        line = f"{self.task}: chosen {self.chosen}"
        if not self.near_tie:
            return line
        p = {r.name: r.probability for r in self.robots}
        shown = ", ".join(f"{n} {p[n]:.3f}" for n in (self.chosen, *self.near_tie))
        return (f"{line} — a near-tie with {', '.join(self.near_tie)} (P(best) {shown}): the evaluator cannot "
                "tell them apart; either will do as well")


class AssignmentEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")

    task: str
    robot: str | None
    score: float | None
    individual_best: str | None
    individual_best_score: float | None
    unassigned_reason: str | None = Field(default=None, description="why the task got no robot (null when it got one)")


class AssignmentReport(BaseModel):
    """Several tasks assigned to the robots of a cell (each robot at most ``capacity`` tasks)."""

    model_config = ConfigDict(extra="forbid")

    capacity: int
    total_score: float
    individual_total_score: float = Field(description="sum of each task's own best, ignoring robot conflicts")
    plan: list[AssignmentEntry]
    allocations: list[AllocationReport]

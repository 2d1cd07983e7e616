"""Synthetic nominal paths and candidates for the evaluator tests (no task plugin needed)."""

from __future__ import annotations

import numpy as np

from agile_core.interfaces import Candidate, NominalPath, RobotPath
from agile_core.robot_spec import RobotSpec

# The paper's robots (§IV-C): stiffness N/m, repeatability mm.
PAPER_ROBOTS = {"panda": (1500.0, 0.10), "ur5e": (2000.0, 0.10), "iiwa": (2500.0, 0.15)}


def force_normalized_dx_m(k, x_m):
    """Paper eqs. 4-6 (the realization module's function when it is there)."""
    try:
        from agile_core.deviation import force_normalized_dx_m as f

        return f(np.asarray(k, float), np.asarray(x_m, float))
    except ImportError:  # pragma: no cover - helper B's module not landed
        k, x_m = np.asarray(k, float), np.asarray(x_m, float)
        return k * x_m / k.mean()


def peg_path(step_mm: float = 1.0, offset_m=(0.0, 0.0, 0.1), seed: int = 0) -> NominalPath:
    """Peg-in-hole-like: 40 mm approach down to the hole mouth, 20 mm into it, with a small lateral wiggle."""
    rng = np.random.default_rng(seed)
    z = np.concatenate([np.arange(40.0, 0.0, -step_mm), np.arange(0.0, -20.0 - 1e-9, -step_mm)]) * 1e-3
    n = len(z)
    s = np.linspace(0.0, 1.0, n)
    x = 0.3e-3 * np.sin(3 * s) * (1 - s)
    y = 0.2e-3 * np.cos(2 * s) * (1 - s) + rng.normal(0.0, 2e-5, n)
    pos = np.stack([x, y, z], axis=1) + np.asarray(offset_m)
    return NominalPath("synthetic_peg", "0" * 64, np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1)), "world")


def path_from(positions_m) -> NominalPath:
    pos = np.asarray(positions_m, dtype=float)
    n = len(pos)
    return NominalPath("synthetic", "0" * 64, np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1)), "world")


def spec(name: str, k: float = 1500.0, rep_mm: float = 0.1) -> RobotSpec:
    return RobotSpec(name=name, model="robosuite:Panda", stiffness_n_per_m=k, repeatability_mm=rep_mm)


def candidate(name: str, dx_m, n: int, feasible: bool = True, reasons=None) -> Candidate:
    dx = np.broadcast_to(np.asarray(dx_m, float), (n,)).copy()
    return Candidate(spec=spec(name), path=None, dx_m=dx, feasible=feasible, reasons=list(reasons or []))


def paper_candidates(n: int) -> list[Candidate]:
    names = list(PAPER_ROBOTS)
    k = [PAPER_ROBOTS[r][0] for r in names]
    x = [PAPER_ROBOTS[r][1] * 1e-3 for r in names]
    dx = force_normalized_dx_m(k, x)
    return [
        Candidate(spec=spec(r, PAPER_ROBOTS[r][0], PAPER_ROBOTS[r][1]), path=None, dx_m=np.full(n, d))
        for r, d in zip(names, dx)
    ]


def realized_path(name: str, positions_m) -> RobotPath:
    """A RobotPath whose object poses are at ``positions_m`` (n, 3) (joint data are placeholders)."""
    pos = np.asarray(positions_m, dtype=float)
    n = len(pos)
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, 3] = pos
    return RobotPath(
        robot=name,
        q=np.zeros((n, 7)),
        T_world_flange=T.copy(),
        T_world_object=T,
        pos_residual_m=np.zeros(n),
        rot_residual_rad=np.zeros(n),
        manipulability=np.ones(n),
        feasible=True,
    )

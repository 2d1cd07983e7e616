"""Error sources injected into a physics run (pure math, no I/O).

Two independent sources, both drawn once per run (a run is one insertion):

* **Robot repeatability** (robot-specific). A catalogue ``±r`` is ISO 9283
  pose repeatability, ``RP = mean(l) + 3·std(l)`` with ``l`` the distance of
  the attained positions from their barycentre. For an isotropic 3-D Gaussian
  with per-axis standard deviation ``σ`` the distance ``l`` is Maxwell
  (chi, 3 dof) distributed, so ``RP = (2√2/√π + 3·√(3 − 8/π))·σ ≈ 3.616·σ``.
  We therefore draw a constant positioning offset ``~ N(0, (r/3.616)² I₃)``
  and add it to every commanded pose of the run.
* **Part localization** (shared by all robots): the 3-D camera of the
  paper's §III-B measures the receiving part with an error; the part really
  sits at ``T_world_part_measured · δ`` while the path is planned for the
  measured pose. ``δ`` is a translation ``~ N(0, σ_loc² I₃)``, default
  ``σ_loc = 0.3 mm``, plus an optional yaw about the part's insertion axis.

Run ``i`` of every robot uses the same seeded stream for the localization
error (common random numbers), so robots are compared on the same parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The ISO 9283 mapping and the cell's localization error live in core: the evaluator's deviation model uses the same.
from agile_core.deviation import (  # noqa: E402
    CHI3_MEAN,  # noqa: F401
    CHI3_STD,  # noqa: F401
    DEFAULT_LOCALIZATION_MM,
    RP_PER_SIGMA,  # noqa: F401
)


def sigma_from_repeatability_m(repeatability_m: float) -> float:
    """Per-axis standard deviation (m) of a Gaussian whose ISO 9283 RP is ``repeatability_m``."""
    return float(repeatability_m) / RP_PER_SIGMA


@dataclass(frozen=True)
class RunErrors:
    """The errors of one run."""

    robot_offset_world_m: np.ndarray  # (3,) added to every commanded object position
    T_measured_true: np.ndarray  # (4, 4) true part pose in the measured part frame

    @property
    def localization_m(self) -> np.ndarray:
        """(3,) translation of the true part relative to the measured one."""
        return self.T_measured_true[:3, 3]


def run_seeds(seed: int, runs: int) -> list[int]:
    """One independent integer seed per run, the same for every robot."""
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(runs)]


def sample_run_errors(
    run_seed: int,
    repeatability_m: float,
    localization_sigma_m: float = DEFAULT_LOCALIZATION_MM * 1e-3,
    localization_yaw_sigma_rad: float = 0.0,
) -> RunErrors:
    """Draw the errors of one run.

    The localization error comes from its own stream derived from ``run_seed``
    only, so it is identical for every robot at the same run index; the
    robot's repeatability offset comes from a second stream.
    """
    loc_rng, rob_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(run_seed).spawn(2))
    d = loc_rng.normal(0.0, localization_sigma_m, 3)
    yaw = loc_rng.normal(0.0, localization_yaw_sigma_rad) if localization_yaw_sigma_rad > 0 else 0.0
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = d
    offset = rob_rng.normal(0.0, sigma_from_repeatability_m(repeatability_m), 3)
    return RunErrors(robot_offset_world_m=offset, T_measured_true=T)

"""Cell-wide defaults shared by the commands (frames: see docs/concepts)."""

from __future__ import annotations

import numpy as np

from agile_core.geometry import parse_target_pose

# Where the receiving part sits unless --target-pose says otherwise: x,y,z in m [, yaw in deg].
DEFAULT_TARGET_POSE = "0,0,0.1"


def default_T_world_part() -> np.ndarray:
    """(4, 4) the part pose of DEFAULT_TARGET_POSE."""
    return parse_target_pose(DEFAULT_TARGET_POSE)

"""Per-model facts for robosuite 1.5.1's single-arm manipulators.

``flange``: the MJCF body robosuite mounts the gripper on ("right_hand" in every
arm model). Its +z axis is the approach direction of the gripper, so a tool
offset along +z reaches the tool centre point. ``q_home`` is robosuite's own
``init_qpos`` (robosuite/models/robots/manipulators/<name>_robot.py), a
comfortable posture with the hand pointing down; it seeds IK and is the
reference posture of the configuration-dependent stiffness model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmModel:
    folder: str  # under robosuite/models/assets/robots/
    flange: str  # MJCF body the gripper is attached to
    q_home: tuple[float, ...]  # rad, robosuite init_qpos


CATALOG: dict[str, ArmModel] = {
    "Panda": ArmModel("panda", "right_hand", (0.0, np.pi / 16.0, 0.0, -np.pi / 2.0 - np.pi / 3.0, 0.0, np.pi - 0.2, np.pi / 4)),
    "UR5e": ArmModel("ur5e", "right_hand", (-0.470, -1.735, 2.480, -2.275, -1.590, -1.991)),
    "IIWA": ArmModel("iiwa", "right_hand", (0.000, 0.650, 0.000, -1.890, 0.000, 0.600, 0.000)),
    "Sawyer": ArmModel("sawyer", "right_hand", (0.0, -1.18, 0.00, 2.18, 0.00, 0.57, -1.57)),
    "Jaco": ArmModel("jaco", "right_hand", (3.192, 3.680, -0.000, 1.170, 0.050, 3.760, 3.142)),
    "Kinova3": ArmModel("kinova3", "right_hand", (0.000, 0.650, 0.000, 1.890, 0.000, 0.600, -np.pi / 2)),
}

FOLDERS = {name: m.folder for name, m in CATALOG.items()}

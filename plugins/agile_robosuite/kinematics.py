"""Forward kinematics and Jacobians of a robosuite arm, by pinocchio from its MJCF.

Frames: pinocchio's world is the robot's base body ("base" in robosuite's
robot.xml); the cell sees it through ``T_world_base``. Jacobians are
LOCAL_WORLD_ALIGNED: the velocity of the flange origin and the angular
velocity, both in base axes (rotate by R_world_base for the cell).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from agile_core.errors import ConfigError

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@lru_cache(maxsize=None)
def _load_model(xml: str) -> pin.Model:
    try:
        return pin.buildModelFromMJCF(xml)
    except Exception as exc:  # noqa: BLE001 - pinocchio raises bare RuntimeError/ValueError
        raise ConfigError(f"{xml}: pinocchio could not build a model from this MJCF: {exc}") from None


class ArmKinematics:
    """A pinocchio model of one arm with a named flange frame.

    Keeps its own ``pin.Data`` (not thread-safe: one instance per thread).
    """

    def __init__(self, mjcf_path: Path, flange: str):
        self.mjcf_path = Path(mjcf_path)
        self.model = _load_model(str(self.mjcf_path))
        self.data = self.model.createData()
        if not self.model.existFrame(flange):
            bodies = [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]
            raise ConfigError(f"{mjcf_path}: no body '{flange}' to use as flange; bodies: {', '.join(bodies)}")
        if self.model.nq != self.model.nv:
            raise ConfigError(f"{mjcf_path}: only revolute/prismatic arms are supported (nq {self.model.nq} != nv {self.model.nv})")
        self.flange = flange
        self.frame_id = self.model.getFrameId(flange)
        self.dof = self.model.nq
        self.joint_names = [self.model.names[i] for i in range(1, self.model.njoints)]
        self.q_lower_rad = np.array(self.model.lowerPositionLimit, dtype=float)  # (dof,) -inf when unlimited
        self.q_upper_rad = np.array(self.model.upperPositionLimit, dtype=float)  # (dof,)

    def fk(self, q: np.ndarray) -> np.ndarray:
        """(dof,) -> T_base_flange (4, 4)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.frame_id].homogeneous

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(dof,) -> (6, dof) [linear; angular] of the flange in base axes."""
        return pin.computeFrameJacobian(self.model, self.data, np.asarray(q, dtype=float), self.frame_id, LWA).copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """(dof,) -> (dof, dof) joint-space inertia of the links (kg·m²; CRBA fills the upper triangle)."""
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(M) + np.triu(M, 1).T

    def fk_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dof,) -> (R_base_flange (3,3), p_base_flange (3,), J (6, dof)) in one kinematics pass."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, LWA)
        M = self.data.oMf[self.frame_id]
        return M.rotation, M.translation, J

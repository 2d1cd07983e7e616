"""Rigid transforms as 4x4 homogeneous matrices (pure math, no I/O).

Naming: ``T_a_b`` maps coordinates in frame b to frame a, so
``T_world_tool = T_world_base @ T_base_flange @ T_flange_tool``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from agile_core.errors import shown as shown_text


def pose_to_matrix(pos_m, rpy_deg) -> np.ndarray:
    """(3,), (3,) roll-pitch-yaw in degrees (R = Rz·Ry·Rx) -> (4, 4)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy_deg, degrees=True).as_matrix()
    T[:3, 3] = pos_m
    return T


def matrix_from_pos_quat(pos_m, quat_wxyz) -> np.ndarray:
    """(..., 3), (..., 4) scalar-first quaternion -> (..., 4, 4)."""
    pos_m = np.asarray(pos_m, dtype=float)
    quat_wxyz = np.asarray(quat_wxyz, dtype=float)
    T = np.zeros(pos_m.shape[:-1] + (4, 4))
    T[..., :3, :3] = Rotation.from_quat(quat_wxyz.reshape(-1, 4), scalar_first=True).as_matrix().reshape(
        pos_m.shape[:-1] + (3, 3)
    )
    T[..., :3, 3] = pos_m
    T[..., 3, 3] = 1.0
    return T


def quat_wxyz_from_matrix(T) -> np.ndarray:
    """(..., 4, 4) -> (..., 4) scalar-first quaternion."""
    T = np.asarray(T, dtype=float)
    q = Rotation.from_matrix(T[..., :3, :3].reshape(-1, 3, 3)).as_quat(scalar_first=True)
    return q.reshape(T.shape[:-2] + (4,))


def invert(T) -> np.ndarray:
    """Inverse of a rigid transform (..., 4, 4) without a general inverse."""
    T = np.asarray(T, dtype=float)
    out = np.zeros_like(T)
    R_t = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = R_t
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", R_t, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def is_rigid(T, atol: float = 1e-6) -> bool:
    """True if T is a proper rigid transform (orthonormal rotation, det +1)."""
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4) or not np.all(np.isfinite(T)):
        return False
    R = T[..., :3, :3]
    eye = np.broadcast_to(np.eye(3), R.shape)
    return bool(
        np.allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=atol)
        and np.allclose(np.linalg.det(R), 1.0, atol=atol)
        and np.allclose(T[..., 3, :], [0, 0, 0, 1], atol=atol)
    )


def yaw_deg(T) -> float:
    """Yaw (about z, degrees) of a (4, 4) or (3, 3) rotation R = Rz·Ry·Rx; inverse of parse_target_pose's yaw."""
    T = np.asarray(T, dtype=float)
    # 1e-9 deg: a yaw of 720 deg comes back as 0, not as the rounding error -2.8e-14 of its matrix
    return round(float(np.degrees(np.arctan2(T[1, 0], T[0, 0]))), 9) + 0.0


MAX_PART_DISTANCE_M = 5.0  # a part farther from the cell origin than this is a unit mistake, not a cell


def parse_target_pose(text: str) -> np.ndarray:
    """``"x,y,z[,yaw_deg]"`` (metres, degrees about the cell z axis) -> T_world_part (4, 4).

    Raises ValueError with the offending text and, for a part farther than
    MAX_PART_DISTANCE_M from the cell origin, the likely cause (millimetres);
    the CLI turns it into a usage error.
    """
    shown = shown_text(text, 80)
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (3, 4):
        raise ValueError(f"--target-pose '{shown}': expected x,y,z or x,y,z,yaw_deg (metres, degrees)")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"--target-pose '{shown}': every value must be a number, e.g. 0.5,0,0.1,30") from None
    if not all(np.isfinite(values)):
        raise ValueError(f"--target-pose '{shown}': values must be finite")
    distance_m = math.hypot(*values[:3])  # no overflow warning for 1e308
    if distance_m > MAX_PART_DISTANCE_M:
        metres = ",".join(f"{v * 1e-3:g}" for v in values[:3]) + (f",{values[3]:g}" if len(values) == 4 else "")
        raise ValueError(
            f"--target-pose '{shown}': the part would be {distance_m:.4g} m from the cell origin (more than "
            f"{MAX_PART_DISTANCE_M:g} m): millimetres in a metres field? {metres} if so"
        )
    yaw = values[3] if len(values) == 4 else 0.0
    return pose_to_matrix(values[:3], [0.0, 0.0, yaw])

"""``RobosuiteRobot``: one robot of the cell, kinematics from robosuite's own MJCF."""

from __future__ import annotations

import numpy as np

from agile_core.errors import AgileError, ConfigError, UnknownNameError
from agile_core.geometry import invert, is_rigid
from agile_core.interfaces import RobotPath
from agile_core.robot_spec import RobotSpec
from agile_robosuite.assets import robot_xml_path
from agile_robosuite.catalog import CATALOG, FOLDERS
from agile_robosuite.ik import IKOptions, solve_path
from agile_robosuite.kinematics import ArmKinematics
from agile_robosuite.verdict import path_verdict

ROBOSUITE_DEFAULT_FRICTIONLOSS_NM = 0.1  # robosuite.models.robots.RobotModel's default for joints without one
ROBOSUITE_DEFAULT_ARMATURE_KGM2 = 5.0  # ... and its rotor armature, 5 / (i + 1) kg·m² for the i-th joint


def _rigid_problem(T: np.ndarray) -> str:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        return f"shape {T.shape}, expected (4, 4)"
    if not np.all(np.isfinite(T)):
        return "it contains NaN or inf"
    R = T[:3, :3]
    return (
        f"|R^T R - I| = {np.abs(R.T @ R - np.eye(3)).max():.2e}, det R = {np.linalg.det(R):.4f}, "
        f"bottom row {T[3].tolist()}"
    )


def _rotation_angle(R: np.ndarray) -> np.ndarray:
    """(n, 3, 3) -> (n,) rotation angles in rad, accurate near zero (via the skew part)."""
    skew = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    cos = (np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arctan2(0.5 * np.linalg.norm(skew, axis=1), cos)


class RobosuiteRobot:
    """A robosuite arm placed in the cell by its :class:`RobotSpec`.

    ``fk``/``jacobian_world``/``solve_path`` work in the cell (world) frame:
    ``T_world_flange = spec.base.matrix() @ T_base_flange``.
    """

    def __init__(self, spec: RobotSpec, ik_options: IKOptions | None = None):
        if spec.family != "robosuite" or spec.model_name not in CATALOG:
            raise UnknownNameError.of("robosuite model", spec.model, [f"robosuite:{m}" for m in CATALOG],
                                      context=f"robot '{spec.name}': ")
        if spec.joint_frictionloss_nm is not None:
            # The physics check simulates robosuite's own friction; a second figure would be silently ignored.
            raise ConfigError(f"robot '{spec.name}' ({spec.model}): joint_frictionloss_nm is for robot models that "
                              f"do not provide their joint friction; robosuite arms read it from robosuite's MJCF "
                              f"(as the physics simulates it): remove the field")
        self.spec = spec
        self.arm = CATALOG[spec.model_name]
        self.mjcf_path = robot_xml_path(spec.model_name, FOLDERS)
        self.kin = ArmKinematics(self.mjcf_path, self.arm.flange)
        self.ik_options = ik_options or IKOptions()
        self.dof = self.kin.dof
        self.joint_names = list(self.kin.joint_names)
        self.q_lower_rad = self.kin.q_lower_rad
        self.q_upper_rad = self.kin.q_upper_rad
        self.q_home = np.array(self.arm.q_home, dtype=float)  # (dof,)
        if self.q_home.shape != (self.dof,):
            raise AgileError(f"robosuite model '{spec.model_name}': home posture has {len(self.q_home)} joints, model {self.dof}")
        self.T_world_base = spec.base.matrix()
        self._R_world_base = self.T_world_base[:3, :3].copy()
        self._T_base_world = invert(self.T_world_base)

    def __repr__(self) -> str:
        return f"RobosuiteRobot({self.spec.name!r}, {self.spec.model}, dof={self.dof})"

    # -- kinematics in the cell frame -----------------------------------------
    def fk(self, q: np.ndarray) -> np.ndarray:
        """(dof,) joint angles in rad -> T_world_flange (4, 4)."""
        return self.T_world_base @ self.kin.fk(q)

    def jacobian_world(self, q: np.ndarray) -> np.ndarray:
        """(dof,) -> (6, dof): flange origin velocity and angular velocity in world axes."""
        J = self.kin.jacobian(q)
        J[:3] = self._R_world_base @ J[:3]
        J[3:] = self._R_world_base @ J[3:]
        return J

    def manipulability(self, q: np.ndarray) -> float:
        """Yoshikawa sqrt(det(J J^T)) of the 6-row flange Jacobian (frame-invariant under rotation)."""
        J = self.kin.jacobian(q)
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def joint_inertia_kgm2(self, q: np.ndarray) -> np.ndarray:
        """(dof, dof) joint-space inertia at q as robosuite simulates it: the links (pinocchio's CRBA of the
        MJCF) plus each joint's rotor armature (its robot.xml's, else robosuite's default ``5 / (i + 1)`` kg·m²,
        ``robot_model.py``; matches MuJoCo's ``mj_fullM`` of the physics scene to 0.01 %)."""
        if getattr(self, "_armature", None) is None:
            joints = self._mjcf_joints()
            default = ROBOSUITE_DEFAULT_ARMATURE_KGM2 / (np.arange(self.dof) + 1.0)
            self._armature = np.array([float(joints[n].get("armature", d)) if n in joints else d
                                       for n, d in zip(self.joint_names, default)])
        return self.kin.mass_matrix(q) + np.diag(self._armature)

    def _mjcf_joints(self) -> dict:
        import xml.etree.ElementTree as ET

        return {j.get("name"): j for j in ET.parse(self.mjcf_path).iter("joint")}

    def joint_frictionloss_nm(self) -> np.ndarray:
        """(dof,) Coulomb friction loss per joint (N·m) as robosuite simulates it.

        robosuite's ``RobotModel`` keeps a ``frictionloss`` its robot.xml sets and
        gives every other joint 0.1 N·m (``robot_model.py``: ``set_joint_attribute(
        "frictionloss", 0.1, force=False)``); read once from the MJCF.
        """
        if getattr(self, "_frictionloss", None) is None:
            joints = self._mjcf_joints()
            self._frictionloss = np.array([float(joints[n].get("frictionloss", ROBOSUITE_DEFAULT_FRICTIONLOSS_NM))
                                           if n in joints else ROBOSUITE_DEFAULT_FRICTIONLOSS_NM
                                           for n in self.joint_names])
        return self._frictionloss.copy()

    # -- IK along a path --------------------------------------------------------
    def solve_path(
        self,
        T_world_object: np.ndarray,
        T_flange_object: np.ndarray,
        q_start: np.ndarray | None = None,
        spin_free: bool = False,
    ) -> RobotPath:
        """IK for every object pose (n, 4, 4) with the object held at ``T_flange_object`` (4, 4).

        ``q_start`` seeds the first point (default: the home posture).
        ``spin_free``: the rotation of the object about its own z axis is
        supplied by the tool (a screwdriver/nutrunner), not the arm; the arm
        then follows position and axis direction only, and the reported
        rotation residual is the axis tilt. Use it for screwing, where the
        path turns the object many times (no wrist joint can). Raises
        AgileError on bad input (non-finite pose naming the step, a tool
        transform that is not rigid); an unreachable path is a verdict, not
        an error.
        """
        name = self.spec.name
        T_world_object = np.asarray(T_world_object, dtype=float)
        if T_world_object.ndim != 3 or T_world_object.shape[1:] != (4, 4) or len(T_world_object) == 0:
            raise AgileError(f"robot '{name}': object path must be (n, 4, 4) with n >= 1, got {T_world_object.shape}")
        bad = np.flatnonzero(~np.isfinite(T_world_object).reshape(len(T_world_object), -1).all(axis=1))
        if len(bad):
            raise AgileError(
                f"robot '{name}': object path pose at step {int(bad[0])} is not finite (NaN or inf)"
                + (f", and {len(bad) - 1} more steps" if len(bad) > 1 else "")
                + "; regenerate the nominal path"
            )
        if not is_rigid(T_world_object, atol=1e-6):
            R = T_world_object[:, :3, :3]
            dev = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).reshape(len(R), -1).max(axis=1)
            k = int(np.argmax(dev))
            raise AgileError(f"robot '{name}': object path pose at step {k} is not a rigid transform (|R^T R - I| = {dev[k]:.2e})")
        T_flange_object = np.asarray(T_flange_object, dtype=float)
        if T_flange_object.shape != (4, 4) or not is_rigid(T_flange_object, atol=1e-6):
            raise AgileError(
                f"robot '{name}': T_flange_object is not a rigid transform ({_rigid_problem(T_flange_object)}); "
                "check the robot's tool pose and the task's T_object_grasp"
            )

        T_base_flange = self._T_base_world @ T_world_object @ invert(T_flange_object)  # (n, 4, 4)
        q0 = self.q_home if q_start is None else np.asarray(q_start, dtype=float)
        if q0.shape != (self.dof,) or not np.all(np.isfinite(q0)):
            raise AgileError(f"robot '{name}': q_start must be {self.dof} finite joint angles, got {q0.tolist()}")
        if spin_free:
            # Control the object origin (on the spin axis) and the axis direction; the spin is the tool's.
            spin_axis_flange = T_flange_object[:3, 2].copy()  # object z in flange coordinates
            point_flange = T_flange_object[:3, 3].copy()
            p_targets = (self._T_base_world @ T_world_object)[:, :3, 3].copy()
        else:
            spin_axis_flange = point_flange = None
            p_targets = T_base_flange[:, :3, 3].copy()
        sol = solve_path(
            self.kin, T_base_flange[:, :3, :3].copy(), p_targets, q0, self.q_home,
            self.ik_options, spin_axis_flange, point_flange,
        )
        T_world_flange = np.empty_like(T_world_object)
        manip = np.empty(len(sol.q))
        for k, qk in enumerate(sol.q):
            J = self.kin.jacobian(qk)  # also updates the flange placement
            T_world_flange[k] = self.T_world_base @ self.kin.data.oMf[self.kin.frame_id].homogeneous
            manip[k] = np.sqrt(max(np.linalg.det(J @ J.T), 0.0))
        # The verdict is on the object, which is what has to go in the hole (the IK converged on the flange).
        T_world_object_achieved = T_world_flange @ T_flange_object
        pos_res = np.linalg.norm(T_world_object[:, :3, 3] - T_world_object_achieved[:, :3, 3], axis=1)
        if spin_free:
            z_t, z_a = T_world_object[:, :3, 2], T_world_object_achieved[:, :3, 2]
            rot_res = np.arctan2(np.linalg.norm(np.cross(z_t, z_a), axis=1), np.einsum("ni,ni->n", z_t, z_a))
        else:
            rot_res = _rotation_angle(np.swapaxes(T_world_object[:, :3, :3], 1, 2) @ T_world_object_achieved[:, :3, :3])
        feasible, reasons = path_verdict(
            name, self.joint_names, self.q_lower_rad, self.q_upper_rad, sol.q, pos_res, rot_res, manip, self.ik_options
        )
        return RobotPath(
            robot=name,
            q=sol.q,
            T_world_flange=T_world_flange,
            T_world_object=T_world_object_achieved,
            pos_residual_m=pos_res,
            rot_residual_rad=rot_res,
            manipulability=manip,
            feasible=feasible,
            reasons=reasons,
        )

    def visual_meshes(self):
        """Link meshes and their world placements per posture, for recordings (see visuals.py)."""
        from agile_robosuite.visuals import robot_visuals

        return robot_visuals(self.kin, self.T_world_base)

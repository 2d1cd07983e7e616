"""The physics scene of one (task, robot): robosuite robot + fixed part + held object.

The robot comes from robosuite's own model class (``robosuite.models.robots.
Panda`` … — its ``robot.xml``, joint damping, armature, friction loss and
torque actuators), merged into robosuite's ``MujocoWorldBase``. The XML is
then opened as a ``mujoco.MjSpec`` to

* place the robot's root body at the YAML base pose,
* add the receiving part as a static body at the *true* part pose,
* add the insertion object as a child body of the robot's hand at
  ``T_flange_object`` (rigidly attached: results are not about grasp slip),
* switch every robot geom out of collision, so the only contacts MuJoCo can
  create are between object geoms (contype 1, conaffinity 0) and part geoms
  (contype 0, conaffinity 1).

The object's tip geom gets a 45° chamfer (``chamfer_m``, default 1 mm, as a
convex mesh): without a lead-in a lateral error larger than the radial
clearance lands the tip on the rim and every run jams (force = stiffness ×
remaining depth, whatever the error); with it, the contact force grows with
the lateral error, which is what the evaluator claims to predict.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import mujoco
import numpy as np

from agile_core.deviation import CONTACT_FRICTION
from agile_core.errors import ConfigError
from agile_core.geometry import quat_wxyz_from_matrix
from agile_core.lead_in import LEAD_IN_CHAMFER_M, chamfered_vertices
from agile_physics.quiet import import_robosuite

HAND_BODY = "right_hand"  # robosuite's end-effector body of every single-arm manipulator
PREFIX = "robot0_"
DEFAULT_FRICTION = CONTACT_FRICTION  # object/part sliding friction: the one figure the deviation model also uses
DEFAULT_CHAMFER_M = LEAD_IN_CHAMFER_M  # the one figure the deviation model's ledge probe also uses

_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
}


@dataclass
class Scene:
    """A compiled scene and the indices a run needs."""

    model: mujoco.MjModel
    data: mujoco.MjData
    robot_model_name: str
    qpos_adr: np.ndarray  # (dof,) arm joints in qpos
    dof_adr: np.ndarray  # (dof,) arm joints in qvel
    actuator_ids: np.ndarray  # (dof,) torque actuators, same order
    site_id: int  # the object's frame (tip) site: the controlled point
    object_body_id: int
    part_body_id: int
    object_geom_ids: np.ndarray
    part_geom_ids: np.ndarray

    @property
    def dof(self) -> int:
        return len(self.dof_adr)

    def set_q(self, q: np.ndarray) -> None:
        """Set the arm configuration (dof,), zero velocity, and recompute kinematics."""
        self.data.qpos[self.qpos_adr] = q
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def T_world_site(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[self.site_id].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self.site_id]
        return T

    def T_world_hand(self) -> np.ndarray:
        b = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, PREFIX + HAND_BODY)
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[b].reshape(3, 3)
        T[:3, 3] = self.data.xpos[b]
        return T


def robosuite_robot(model_name: str):
    """A fresh robosuite ``ManipulatorModel`` for a YAML model name (``Panda``, ``UR5e`` …)."""
    import_robosuite()
    import robosuite.models.robots as rr

    cls = getattr(rr, model_name, None)
    if cls is None:
        names = sorted(n for n in dir(rr) if n[:1].isupper() and n not in ("RobotModel", "ManipulatorModel"))
        raise ConfigError(f"robosuite has no robot model '{model_name}'; available: {', '.join(names)}")
    return cls(idn=0)


def _add_geoms(spec, body, geoms: list[dict], contype: int, conaffinity: int, friction: float, rgba,
               chamfer_m: float = 0.0) -> None:
    for i, g in enumerate(geoms):
        verts = chamfered_vertices(g, chamfer_m)
        if verts is not None:
            mesh_name = f"{body.name}_chamfered_{i}"
            spec.add_mesh(name=mesh_name, uservert=verts.ravel().tolist())
            body.add_geom(name=g.get("name", ""), type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name,
                          contype=contype, conaffinity=conaffinity, condim=3,
                          friction=[friction, 0.005, 0.0001], rgba=rgba)
            continue
        if g["type"] == "mesh":  # an STL/OBJ (a convex piece of a decomposed CAD part): MuJoCo collides its hull
            mesh_name = f"{body.name}_{g.get('name', i)}"
            spec.add_mesh(name=mesh_name, file=g["mesh_file"])
            body.add_geom(name=g.get("name", ""), type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name,
                          pos=list(g.get("pos_m", [0, 0, 0])), quat=list(g.get("quat_wxyz", [1, 0, 0, 0])),
                          contype=contype, conaffinity=conaffinity, condim=3,
                          friction=[friction, 0.005, 0.0001], rgba=rgba)
            continue
        kind = _GEOM_TYPES.get(g["type"])
        if kind is None:
            raise ConfigError(
                f"geom '{g.get('name')}': type '{g['type']}' is not supported by the physics scene; "
                f"use one of {', '.join(_GEOM_TYPES)}"
            )
        size = list(g["size_m"]) + [0.0] * (3 - len(g["size_m"]))
        body.add_geom(
            name=g.get("name", ""),
            type=kind,
            size=size,
            pos=list(g.get("pos_m", [0, 0, 0])),
            quat=list(g.get("quat_wxyz", [1, 0, 0, 0])),
            contype=contype,
            conaffinity=conaffinity,
            condim=3,
            friction=[friction, 0.005, 0.0001],
            rgba=rgba,
        )


def _compile(spec) -> mujoco.MjModel:
    """``spec.compile()``; a robot visual mesh MuJoCo finds too thin for a volume (Sawyer's ``head_1``)
    gets shell inertia instead, as MuJoCo's message suggests, and the spec is compiled again."""
    for _ in range(len(spec.meshes) + 1):
        try:
            return spec.compile()
        except ValueError as exc:
            m = re.search(r"mesh volume is too small: (\S+)", str(exc))
            mesh = spec.mesh(m.group(1)) if m else None
            if mesh is None or mesh.inertia == mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL:
                raise
            mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    return spec.compile()


def build_scene(
    model_name: str,
    T_world_base: np.ndarray,
    geoms: list[dict],
    T_world_part: np.ndarray,
    T_flange_object: np.ndarray,
    T_hand_flange: np.ndarray | None = None,
    friction: float = DEFAULT_FRICTION,
    chamfer_m: float = DEFAULT_CHAMFER_M,
    timestep_s: float = 0.002,
) -> Scene:
    """Compile the scene of module docstring.

    ``geoms`` follow the task API (``body`` "part" | "object", MuJoCo size
    semantics, pose in the body frame). ``T_hand_flange`` (4, 4) is where the
    kinematic model's flange sits in robosuite's hand body (identity when the
    robot plugin's flange *is* the hand body).
    """
    import_robosuite()
    from robosuite.models.world import MujocoWorldBase

    robot = robosuite_robot(model_name)
    world = MujocoWorldBase()
    world.merge(robot)
    spec = mujoco.MjSpec.from_string(world.get_xml())
    spec.option.timestep = timestep_s

    for g in spec.geoms:  # robot (and anything robosuite added) never collides
        g.contype = 0
        g.conaffinity = 0

    base = spec.body(PREFIX + "base")
    base.pos = list(T_world_base[:3, 3])
    base.quat = list(quat_wxyz_from_matrix(T_world_base))

    part_geoms = [g for g in geoms if g["body"] == "part"]
    object_geoms = [g for g in geoms if g["body"] == "object"]
    if not part_geoms or not object_geoms:
        raise ConfigError("the task's geoms() must contain both 'part' and 'object' geoms for the physics scene")
    part = spec.worldbody.add_body(
        name="part", pos=list(T_world_part[:3, 3]), quat=list(quat_wxyz_from_matrix(T_world_part))
    )
    _add_geoms(spec, part, part_geoms, contype=0, conaffinity=1, friction=friction, rgba=[0.6, 0.6, 0.65, 1])

    T_hand_object = (np.eye(4) if T_hand_flange is None else T_hand_flange) @ T_flange_object
    hand = spec.body(PREFIX + HAND_BODY)
    obj = hand.add_body(
        name="object", pos=list(T_hand_object[:3, 3]), quat=list(quat_wxyz_from_matrix(T_hand_object))
    )
    _add_geoms(spec, obj, object_geoms, contype=1, conaffinity=0, friction=friction, rgba=[0.85, 0.55, 0.2, 1],
               chamfer_m=chamfer_m)
    obj.add_site(name="object_frame", pos=[0, 0, 0], size=[0.002, 0.002, 0.002])

    model = _compile(spec)
    data = mujoco.MjData(model)
    jnames = [PREFIX + n for n in robot.joints] if not robot.joints[0].startswith(PREFIX) else list(robot.joints)
    jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in jnames]
    act_for_joint = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
    missing = [n for n, j in zip(jnames, jids) if j not in act_for_joint]
    if missing:
        raise ConfigError(f"robosuite model '{model_name}' has no torque actuator for joints {missing}")
    obj_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "object")
    part_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "part")
    return Scene(
        model=model,
        data=data,
        robot_model_name=model_name,
        qpos_adr=np.array([model.jnt_qposadr[j] for j in jids]),
        dof_adr=np.array([model.jnt_dofadr[j] for j in jids]),
        actuator_ids=np.array([act_for_joint[j] for j in jids]),
        site_id=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "object_frame"),
        object_body_id=obj_id,
        part_body_id=part_id,
        object_geom_ids=np.flatnonzero(model.geom_bodyid == obj_id),
        part_geom_ids=np.flatnonzero(model.geom_bodyid == part_id),
    )

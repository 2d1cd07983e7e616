"""robosuite arms through pinocchio: the kinematics agree with MuJoCo on the same MJCF."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from agile_core.errors import UnknownNameError
from agile_core.robots import load_robot_file
from agile_core.robot_spec import RobotSpec
from agile_robosuite.catalog import CATALOG
from agile_robosuite.model import RobosuiteRobot
from conftest import ROBOT_YAMLS


def _mujoco_model(xml):
    spec = mujoco.MjSpec.from_file(str(xml))
    # Sawyer's head mesh is too thin for MuJoCo's volume inertia; kinematics do not use inertia.
    for mesh in spec.meshes:
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    return spec.compile()


def _random_q(robot, rng, n):
    lo = np.where(np.isfinite(robot.q_lower_rad), robot.q_lower_rad, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper_rad), robot.q_upper_rad, np.pi)
    return rng.uniform(lo, hi, size=(n, robot.dof))


def _check_fk_against_mujoco(robot: RobosuiteRobot, n=25):
    m = _mujoco_model(robot.mjcf_path)
    d = mujoco.MjData(m)
    assert m.nq == robot.dof
    assert [m.joint(j).name for j in range(m.njnt)] == robot.joint_names
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.arm.flange)
    for q in _random_q(robot, np.random.default_rng(1), n):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        T_base_flange = np.eye(4)
        T_base_flange[:3, :3] = d.xmat[body].reshape(3, 3)
        T_base_flange[:3, 3] = d.xpos[body]
        T_world_flange = robot.fk(q)
        np.testing.assert_allclose(T_world_flange, robot.T_world_base @ T_base_flange, atol=1e-6, rtol=0)


@pytest.mark.parametrize("yaml_path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_fk_agrees_with_mujoco_on_the_same_mjcf(yaml_path):
    robot = RobosuiteRobot(load_robot_file(yaml_path))
    assert robot.mjcf_path.name == "robot.xml" and "robosuite" in str(robot.mjcf_path)
    _check_fk_against_mujoco(robot)


@pytest.mark.parametrize("model", sorted(set(CATALOG) - {"Panda", "UR5e", "IIWA"}))
def test_other_robosuite_arms_build_and_agree(model):
    spec = RobotSpec(name="x", model=f"robosuite:{model}", stiffness_n_per_m=1000, repeatability_mm=0.1)
    _check_fk_against_mujoco(RobosuiteRobot(spec), n=5)


@pytest.mark.parametrize("yaml_path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_world_jacobian_matches_finite_differences(yaml_path):
    robot = RobosuiteRobot(load_robot_file(yaml_path))
    q = robot.q_home + 0.1
    J = robot.jacobian_world(q)
    assert J.shape == (6, robot.dof)
    h = 1e-6
    T0 = robot.fk(q)
    for j in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[j] = h
        T1 = robot.fk(q + dq)
        v = (T1[:3, 3] - T0[:3, 3]) / h
        W = (T1[:3, :3] @ T0[:3, :3].T - np.eye(3)) / h  # skew(omega) to first order
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(J[:3, j], v, atol=1e-5)
        np.testing.assert_allclose(J[3:, j], w, atol=1e-5)


@pytest.mark.parametrize("yaml_path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_home_posture_is_inside_the_limits_and_points_the_hand_down(yaml_path):
    robot = RobosuiteRobot(load_robot_file(yaml_path))
    assert np.all(robot.q_home > robot.q_lower_rad) and np.all(robot.q_home < robot.q_upper_rad)
    # The flange +z (gripper approach) points down at home: the frame choice documented in docs/robots.md.
    assert robot.fk(robot.q_home)[2, 2] < -0.95
    assert robot.manipulability(robot.q_home) > 1e-3


def test_registry_builds_the_model_from_the_spec():
    from agile_core.registry import default_registry

    spec = load_robot_file(ROBOT_YAMLS[0])
    robot = default_registry().robot_model(spec)
    assert isinstance(robot, RobosuiteRobot)
    assert robot.spec is spec and robot.dof == len(robot.joint_names) == len(robot.q_home)


def test_unknown_robosuite_model_is_a_clear_error():
    spec = RobotSpec(name="bad", model="robosuite:UR6", stiffness_n_per_m=1000, repeatability_mm=0.1)
    with pytest.raises(UnknownNameError, match=r"robot 'bad': unknown robosuite model 'robosuite:UR6'; available: .*robosuite:Panda"):
        RobosuiteRobot(spec)


def test_docs_robot_reference_matches_the_schema():
    # docs/robots.md documents every field of the robot YAML with the schema's own description.
    from conftest import PROJECT

    from agile_core.robot_spec import Pose

    doc = (PROJECT / "docs" / "robots.md").read_text()
    rows = {line.split("|")[1].strip().strip("`"): line for line in doc.splitlines() if line.startswith("| `")}
    for model in (RobotSpec, Pose):
        for name, field in model.model_fields.items():
            assert name in rows, f"docs/robots.md has no row for {model.__name__}.{name}"
            assert field.description in rows[name], f"{name}: docs say {rows[name]!r}, schema says {field.description!r}"
    for model in CATALOG:
        assert f"| {model} |" in doc


@pytest.mark.parametrize("model", sorted(CATALOG))
def test_joint_inertia_is_the_physics_scenes_mass_matrix(model):
    """Links by pinocchio plus robosuite's rotor armature = MuJoCo's mj_fullM of the robot robosuite builds
    (robosuite's own model class: its robot.xml and the defaults it adds), at random postures."""
    from agile_physics.scene import robosuite_robot

    robot = RobosuiteRobot(RobotSpec(name="x", model=f"robosuite:{model}", stiffness_n_per_m=1000,
                                     repeatability_mm=0.1))
    spec = mujoco.MjSpec.from_string(robosuite_robot(model).get_xml())
    for mesh in spec.meshes:  # Sawyer's head mesh: shell inertia, as the physics scene compiles it
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    m = spec.compile()
    d = mujoco.MjData(m)
    adr = [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "robot0_" + n)] for n in robot.joint_names]
    qadr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "robot0_" + n)] for n in robot.joint_names]
    for q in _random_q(robot, np.random.default_rng(2), 5):
        d.qpos[qadr] = q
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, M, d.qM)
        np.testing.assert_allclose(robot.joint_inertia_kgm2(q), M[np.ix_(adr, adr)], rtol=1e-3, atol=1e-3)


def test_a_friction_figure_a_robosuite_arm_would_ignore_is_refused(tmp_path, cli):
    """robosuite arms take their joint friction from robosuite's MJCF; a YAML figure would be silently unused."""
    (tmp_path / "p.yaml").write_text("name: p\nmodel: robosuite:Panda\nstiffness_n_per_m: 1500\nrepeatability_mm: 0.1\n"
                                     "joint_frictionloss_nm: [0.1, 0.2]\n")
    result = cli("allocate", "peg_in_hole", "--robots-dir", str(tmp_path), "--robots", "p")
    assert result.exit_code != 0
    assert "robot 'p' (robosuite:Panda): joint_frictionloss_nm is for robot models" in result.output
    assert "Traceback" not in result.output

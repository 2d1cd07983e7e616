"""IK along a path: round trips, verdicts with reasons, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from agile_core.errors import AgileError
from agile_core.geometry import invert, pose_to_matrix
from agile_core.robots import load_robot_file
from agile_core.robot_spec import Pose
from agile_robosuite.ik import IKOptions
from agile_robosuite.model import RobosuiteRobot
from conftest import ROBOT_YAMLS

T_WORLD_PART = pose_to_matrix([0.0, 0.0, 0.1], [0, 0, 0])  # the cell's default part pose
T_OBJECT_GRASP = pose_to_matrix([0.0, 0.0, 0.05], [180, 0, 0])  # held 50 mm up the object, tool z down


def vertical_approach(n=31, height_m=0.06):
    """(n, 4, 4) T_part_object: 60 mm straight down onto the hole in 2 mm steps."""
    T = np.repeat(np.eye(4)[None], n, axis=0)
    T[:, 2, 3] = np.linspace(height_m, 0.0, n)
    return T


def robot_from(yaml_path, **base) -> RobosuiteRobot:
    spec = load_robot_file(yaml_path)
    if base:
        spec = spec.model_copy(update={"base": Pose(**base)})
    return RobosuiteRobot(spec)


def flange_object(robot):
    return robot.spec.tool.matrix() @ invert(T_OBJECT_GRASP)


@pytest.fixture(params=ROBOT_YAMLS, ids=lambda p: p.stem)
def robot(request):
    return robot_from(request.param)


def test_round_trip_of_a_joint_trajectory(robot):
    # A smooth joint path around home -> FK -> IK must give back the poses to solver precision.
    s = np.linspace(0.0, 1.0, 40)[:, None]
    q_true = robot.q_home + 0.15 * np.sin(2.0 * s + np.arange(robot.dof)) * s
    assert np.all(q_true > robot.q_lower_rad + 0.02) and np.all(q_true < robot.q_upper_rad - 0.02)
    T_world_flange = np.stack([robot.fk(q) for q in q_true])
    path = robot.solve_path(T_world_flange, np.eye(4), q_start=q_true[0])
    assert path.feasible, path.reasons
    np.testing.assert_allclose(path.pos_residual_m, 0.0, atol=1e-8)
    np.testing.assert_allclose(path.rot_residual_rad, 0.0, atol=1e-7)
    np.testing.assert_allclose(path.T_world_flange, T_world_flange, atol=1e-8)
    for q, T in zip(path.q, path.T_world_flange):
        np.testing.assert_allclose(robot.fk(q), T, atol=1e-12)


def test_default_cell_reaches_the_vertical_approach(robot):
    T_world_object = T_WORLD_PART @ vertical_approach()
    T_flange_object = flange_object(robot)
    path = robot.solve_path(T_world_object, T_flange_object)
    assert path.feasible, path.reasons
    assert path.reasons == []
    assert path.q.shape == (31, robot.dof)
    assert path.pos_residual_m.max() <= 1e-5  # the 0.01 mm target
    np.testing.assert_allclose(path.T_world_object, T_world_object, atol=1e-6)
    np.testing.assert_allclose(path.T_world_object, path.T_world_flange @ T_flange_object, atol=1e-12)
    assert np.all(path.q >= robot.q_lower_rad) and np.all(path.q <= robot.q_upper_rad)
    # Comfortable placement: well-conditioned all along, smooth joint path (2 mm steps).
    assert path.manipulability.min() > 0.05
    assert np.abs(np.diff(path.q, axis=0)).max() < 0.05
    J = robot.jacobian_world(path.q[0])
    np.testing.assert_allclose(path.manipulability[0], np.sqrt(np.linalg.det(J @ J.T)), rtol=1e-9)


@pytest.mark.parametrize("yaml_path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_out_of_reach_base_is_infeasible_naming_robot_and_step(yaml_path):
    robot = robot_from(yaml_path, pos_m=[0.0, -2.0, 0.0])
    path = robot.solve_path(T_WORLD_PART @ vertical_approach(), flange_object(robot))
    assert not path.feasible
    assert path.reasons[0].startswith(f"{robot.spec.name}: unreachable at step 0 by ")
    # Roughly 2 m away minus the arm's reach: at least a metre short, and the reason says so in mm.
    assert path.pos_residual_m.min() > 1.0
    assert f"{path.pos_residual_m[0] * 1e3:.2f} mm" in path.reasons[0]


def test_path_leaving_the_workspace_names_the_first_missed_step():
    robot = robot_from(ROBOT_YAMLS[0])  # iiwa at (0, 0.6, 0) facing the part
    n = 60
    T = np.repeat(np.eye(4)[None], n, axis=0)
    T[:, 1, 3] = np.linspace(0.0, -0.6, n)  # slide away from the robot until out of reach
    path = robot.solve_path(T_WORLD_PART @ T, flange_object(robot))
    assert not path.feasible
    missed = np.flatnonzero(path.pos_residual_m > robot.ik_options.pos_tol_m)
    assert 0 < missed[0] < n - 1
    assert np.all(path.pos_residual_m[: missed[0]] <= 1e-5)
    assert f"unreachable at step {missed[0]} by" in path.reasons[0]


def test_joint_limit_is_reported():
    # iiwa too close to the part: the elbow folds onto joint_4's limit.
    robot = robot_from(ROBOT_YAMLS[0], pos_m=[0.0, 0.4, 0.0], rpy_deg=[0, 0, -90])
    path = robot.solve_path(T_WORLD_PART @ vertical_approach(), flange_object(robot))
    assert not path.feasible
    assert any("joint joint_4 at its lower limit" in r for r in path.reasons), path.reasons
    assert np.all(path.q >= robot.q_lower_rad)


def test_near_singularity_is_reported():
    # UR5e sweeping wrist_2 through 0: wrist_1 and wrist_3 axes align (a wrist singularity). Every pose
    # is reachable by construction, so only the singularity can make the path infeasible.
    robot = robot_from(ROBOT_YAMLS[2])
    assert robot.joint_names[4] == "wrist_2_joint"
    q = np.repeat(robot.q_home[None], 31, axis=0)
    q[:, 4] = np.linspace(-0.3, 0.3, 31)
    path = robot.solve_path(np.stack([robot.fk(x) for x in q]), np.eye(4), q_start=q[0])
    assert path.pos_residual_m.max() <= 1e-5
    assert path.manipulability[15] < 1e-6 < path.manipulability[0]
    assert not path.feasible
    first = int(np.flatnonzero(path.manipulability < robot.ik_options.min_manipulability)[0])
    assert path.reasons == [
        f"ur5e: near a singularity at step {first}: manipulability {path.manipulability[first]:.2e} < 1e-03 (and 2 more steps)"
    ]


def test_no_success_without_convergence():
    robot = robot_from(ROBOT_YAMLS[1])
    # One seed, one iteration: cannot get from home to the path, so it must not claim success.
    robot.ik_options = IKOptions(n_seeds=1, max_iter_seed=1, max_iter_track=1)
    path = robot.solve_path(T_WORLD_PART @ vertical_approach(), flange_object(robot))
    assert not path.feasible
    assert path.pos_residual_m[0] > 1e-5
    assert "unreachable at step 0" in path.reasons[0]


def test_nan_in_path_is_an_error_naming_the_step(robot):
    T = T_WORLD_PART @ vertical_approach()
    T[7, 0, 3] = np.nan
    with pytest.raises(AgileError, match=rf"robot '{robot.spec.name}': object path pose at step 7 is not finite"):
        robot.solve_path(T, flange_object(robot))


def test_non_rigid_tool_transform_is_an_error(robot):
    T_flange_object = flange_object(robot)
    T_flange_object[:3, :3] *= 1.1  # scaled, not a rotation
    with pytest.raises(AgileError, match=r"T_flange_object is not a rigid transform .*det R = 1\.33"):
        robot.solve_path(T_WORLD_PART @ vertical_approach(), T_flange_object)


def test_bad_path_shape_is_an_error(robot):
    with pytest.raises(AgileError, match=r"must be \(n, 4, 4\)"):
        robot.solve_path(np.eye(4), flange_object(robot))


def screwing_path(turns=6.4, pitch_m=1.25e-3, n=161):
    """(n, 4, 4) T_part_object: a screw turning in by ``turns`` (right-hand thread, advancing -z)."""
    angle = np.linspace(0.0, 2 * np.pi * turns, n)
    T = np.stack([pose_to_matrix([0, 0, 0], [0, 0, np.degrees(a)]) for a in angle])
    T[:, 2, 3] = turns * pitch_m - angle / (2 * np.pi) * pitch_m
    return T


def test_screwing_needs_a_spinning_tool(robot):
    T_world_object = T_WORLD_PART @ screwing_path()
    # 40 rad about the axis: no arm's wrist can turn that far, and the verdict must say so.
    held = robot.solve_path(T_world_object, flange_object(robot))
    assert not held.feasible
    assert any("limit" in r or "unreachable" in r for r in held.reasons), held.reasons
    # With the spin supplied by the tool the arm only holds position and axis: feasible and exact.
    spun = robot.solve_path(T_world_object, flange_object(robot), spin_free=True)
    assert spun.feasible, spun.reasons
    assert spun.pos_residual_m.max() <= 1e-5 and spun.rot_residual_rad.max() <= 1e-4
    np.testing.assert_allclose(spun.T_world_object[:, :3, 2], T_world_object[:, :3, 2], atol=1e-6)
    assert np.abs(np.diff(spun.q, axis=0)).max() < 0.05


def test_redundant_arm_moves_away_from_a_joint_limit_while_tracking():
    # Panda starting 0.03 rad below joint3's upper limit: the null space (7 joints, 6-D task) is used
    # to back off while the flange follows a 60 mm descent exactly.
    robot = robot_from(ROBOT_YAMLS[1])
    q0 = robot.q_home.copy()
    q0[2] = robot.q_upper_rad[2] - 0.03
    T = np.repeat(robot.fk(q0)[None], 31, axis=0)
    T[:, 2, 3] -= np.linspace(0.0, 0.06, 31)
    clearance = {}
    for gain in (0.5, 0.0):
        robot.ik_options = IKOptions(limit_gain=gain)
        path = robot.solve_path(T, np.eye(4), q_start=q0)
        assert path.feasible, path.reasons
        assert path.pos_residual_m.max() <= 1e-8
        clearance[gain] = robot.q_upper_rad[2] - path.q[:, 2]
    assert clearance[0.5][5] > 0.1 > clearance[0.0][5]
    assert np.all(clearance[0.5][1:] > clearance[0.0][1:])


def test_spinning_tool_with_an_off_axis_tool_offset():
    # The tool centre 20 mm off the flange axis: spinning about the object axis must not move the object.
    robot = robot_from(ROBOT_YAMLS[1])
    T_flange_object = pose_to_matrix([0.02, 0.0, 0.1], [0, 0, 0]) @ invert(T_OBJECT_GRASP)
    T_world_object = T_WORLD_PART @ screwing_path()
    path = robot.solve_path(T_world_object, T_flange_object, spin_free=True)
    assert path.feasible, path.reasons
    np.testing.assert_allclose(path.T_world_object[:, :3, 3], T_world_object[:, :3, 3], atol=1e-8)
    np.testing.assert_allclose(path.T_world_object[:, :3, 2], T_world_object[:, :3, 2], atol=1e-7)

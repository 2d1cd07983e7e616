"""Realization: the paper's eqs. 4-6 and the configuration-dependent model."""

from __future__ import annotations

import numpy as np
import pytest

from agile_core.geometry import pose_to_matrix
from agile_core.interfaces import RobotPath
from agile_core.deviation import (
    calibrate_joint_model,
    configuration_realization,
    force_normalized_dx_m,
    motion_directions,
    realize,
    realize_details,
)
from agile_core.robots import load_robot_file
from agile_robosuite.model import RobosuiteRobot
from conftest import ROBOT_YAMLS
from test_ik import T_WORLD_PART, flange_object, robot_from, vertical_approach

PAPER = {"panda": (1500.0, 0.1, 0.075), "ur5e": (2000.0, 0.1, 0.100), "iiwa": (2500.0, 0.15, 0.1875)}


def test_paper_numbers():
    k = [PAPER[n][0] for n in PAPER]
    x_m = [PAPER[n][1] * 1e-3 for n in PAPER]
    np.testing.assert_allclose(force_normalized_dx_m(k, x_m) * 1e3, [0.075, 0.100, 0.1875], rtol=1e-12)


def test_static_realize_uses_the_yaml_values_constant_along_the_path():
    specs = [load_robot_file(p) for p in ROBOT_YAMLS]
    dx = realize(specs, [None] * 3, [None] * 3, model="static", direction_world=np.tile([0, 0, 1.0], (7, 1)))
    for spec, d in zip(specs, dx):
        assert d.shape == (7,)
        np.testing.assert_allclose(d * 1e3, PAPER[spec.name][2], rtol=1e-12)
    assert min(zip(dx, specs), key=lambda t: t[0][0])[1].name == "panda"  # the paper's winner


@pytest.mark.parametrize("bad", [([1500, 0], [1e-4, 1e-4]), ([1500], [1e-4, 1e-4]), ([1500, np.nan], [1e-4, 1e-4])])
def test_bad_stiffness_is_an_error(bad):
    with pytest.raises(ValueError):
        force_normalized_dx_m(*bad)


def test_unknown_model_is_an_error():
    spec = load_robot_file(ROBOT_YAMLS[0])
    with pytest.raises(ValueError, match="unknown realization model 'dynamic'; available: physical, paper, configuration"):
        realize([spec], [None], [None], model="dynamic", direction_world=np.zeros((2, 3)) + 1)


def _home_path(robot: RobosuiteRobot, n=3) -> RobotPath:
    q = np.repeat(robot.q_home[None], n, axis=0)
    T = np.stack([robot.fk(x) for x in q])
    return RobotPath(robot.spec.name, q, T, T, np.zeros(n), np.zeros(n), np.ones(n), True, [])


@pytest.mark.parametrize("yaml_path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_configuration_model_is_calibrated_to_the_catalogue_at_home(yaml_path):
    robot = RobosuiteRobot(load_robot_file(yaml_path))
    path = _home_path(robot)
    tool_axis = robot.fk(robot.q_home)[:3, 2]
    (r,) = realize_details([robot.spec], [path], [robot], "configuration", direction_world=tool_axis)
    np.testing.assert_allclose(r.stiffness_n_per_m, robot.spec.stiffness_n_per_m, rtol=1e-9)
    np.testing.assert_allclose(r.error_m, robot.spec.repeatability_mm * 1e-3, rtol=1e-9)
    # One robot alone: k_ref is its own stiffness, so dx is its repeatability.
    np.testing.assert_allclose(r.dx_m, robot.spec.repeatability_mm * 1e-3, rtol=1e-9)


def test_directional_stiffness_is_j_inverse_transpose_kq_j_inverse():
    # UR5e has a square (6, 6) Jacobian, so K_x = J^-T K_q J^-1 exists; a force along d with free moments
    # sees the stiffness 1 / (d^T K_x^-1 d)[translational block].
    robot = RobosuiteRobot(load_robot_file(ROBOT_YAMLS[2]))
    q = robot.q_home + 0.2
    J = robot.jacobian_world(q)
    joint = calibrate_joint_model(robot.jacobian_world(robot.q_home)[:3], [0, 0, 1.0], 2000.0, 1e-4)
    K_q = joint.stiffness_nm_per_rad * np.eye(6)
    J_inv = np.linalg.inv(J)
    K_x = J_inv.T @ K_q @ J_inv
    d = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    expected = 1.0 / (d @ np.linalg.inv(K_x)[:3, :3] @ d)
    r = configuration_realization(J[None, :3], d[None], joint, 2000.0)
    np.testing.assert_allclose(r.stiffness_n_per_m, [expected], rtol=1e-9)
    # And the positioning error: covariance J Sigma_q J^T along d.
    Sigma_x = J[:3] @ (joint.repeatability_rad**2 * np.eye(6)) @ J[:3].T
    np.testing.assert_allclose(r.error_m, [np.sqrt(d @ Sigma_x @ d)], rtol=1e-9)


def _dx_configuration(robot: RobosuiteRobot, T_world_part):
    path = robot.solve_path(T_world_part @ vertical_approach(), flange_object(robot))
    assert path.feasible, path.reasons
    (dx,) = realize([robot.spec], [path], [robot], "configuration", direction_world=[0, 0, 1.0])
    return dx, path


def test_stretched_posture_gives_a_larger_dx_than_a_comfortable_one():
    panda = ROBOT_YAMLS[1]
    comfortable, p_ok = _dx_configuration(robot_from(panda), T_WORLD_PART)
    # Same robot, part raised so the arm stretches up along the insertion axis (towards the reach singularity).
    stretched, p_st = _dx_configuration(
        robot_from(panda, pos_m=[0.0, -0.25, 0.0], rpy_deg=[0, 0, 90]), pose_to_matrix([0, 0, 0.7], [0, 0, 0])
    )
    assert p_st.manipulability.min() < 0.5 * p_ok.manipulability.min()
    assert stretched.min() > 1.5 * comfortable.max()
    # The static model cannot tell the two placements apart.
    spec = load_robot_file(panda)
    for p in (p_ok, p_st):
        (static,) = realize([spec], [p], [None], "static")
        np.testing.assert_allclose(static, spec.repeatability_mm * 1e-3)


def test_configuration_dx_follows_the_posture_along_the_path():
    # A long descent: the gradient of dx along the path is real, not a constant.
    robot = robot_from(ROBOT_YAMLS[1])
    T = np.repeat(np.eye(4)[None], 41, axis=0)
    T[:, 2, 3] = np.linspace(0.4, 0.0, 41)
    path = robot.solve_path(T_WORLD_PART @ T, flange_object(robot))
    assert path.feasible, path.reasons
    (dx,) = realize([robot.spec], [path], [robot], "configuration")  # direction from the path itself
    assert np.ptp(dx) > 0.05 * dx.mean()


def test_motion_directions_from_positions():
    p = np.zeros((5, 3))
    p[:, 2] = [0.3, 0.2, 0.2, 0.2, 0.1]  # stops in the middle (e.g. a screwing turn)
    d = motion_directions(p, fallback=[1.0, 0, 0])
    np.testing.assert_allclose(d, np.tile([0, 0, -1.0], (5, 1)))
    np.testing.assert_allclose(motion_directions(np.zeros((3, 3)), [0, 1.0, 0]), np.tile([0, 1.0, 0], (3, 1)))


# -- the physical model (default) ----------------------------------------------------------------------------
def test_physical_dx_strictly_increases_in_every_source_from_0_01_to_5_mm():
    from agile_core.deviation import physical_realization

    sweep = np.geomspace(0.01e-3, 5e-3, 30)
    base = dict(k_n_per_m=1500.0, repeatability_m=0.1e-3, localization_m=0.3e-3, radial_clearance_m=0.1e-3,
                trail_m=np.array([0.2e-3]), k_ref_n_per_m=2000.0)
    for key in ("localization_m", "repeatability_m"):
        dx = [physical_realization(**{**base, key: v}).dx_m[0] for v in sweep]
        assert np.all(np.diff(dx) > 0), key
    # the friction trail behind the last motion
    dx = [physical_realization(**{**base, "trail_m": np.array([e])}).dx_m[0] for e in sweep]
    assert np.all(np.diff(dx) > 0)
    # a 2x larger shared error gives a visibly larger hold force, at any size
    for v in (0.01e-3, 0.1e-3, 1e-3, 2.5e-3):
        a, b = (physical_realization(**{**base, "localization_m": x, "repeatability_m": 0.0,
                                        "trail_m": np.array([0.0])}).dx_m[0] for x in (v, 2 * v))
        assert b > 1.5 * a


def _fit(depth_mm, engaged_mm=20.0, clearance_mm=0.2, tol_mm=2.0):
    from agile_core.deviation import Fit

    return Fit(np.asarray(depth_mm, dtype=float) * 1e-3, engaged_mm * 1e-3, 0.5 * clearance_mm * 1e-3, tol_mm * 1e-3)


def test_stall_is_whitneys_two_point_force_balance():
    """Where the tip stops, the push k (D - l) - F_a equals the wall friction 2 mu (tau - k_r c / l) / l."""
    from agile_core.deviation import CONTACT_FRICTION, stall

    k, F_a, tau, k_r = 600.0, 0.5, 0.34, 600.0 * 0.15**2
    fit = _fit([20.0])
    depth, force, _ = stall(fit, k, np.array([F_a]), np.array([tau]), 5e-3, k_r)
    l = float(depth[0])
    push = k * (20e-3 - l) - F_a
    resist = 2 * CONTACT_FRICTION * (tau - k_r * 0.2e-3 / l) / l
    step = 20e-3 / 255
    assert 5e-3 <= l < 20e-3 - 2e-3  # a soft arm jams short of the tolerance
    assert resist >= push > 2 * CONTACT_FRICTION * (tau - k_r * 0.2e-3 / (l - step)) / (l - step) - k * step
    assert force[0] == pytest.approx(push)


def test_no_tilt_friction_or_no_tilt_means_no_stall_force():
    from agile_core.deviation import stall

    fit = _fit(np.linspace(-5, 20, 11))
    k_r = 1500.0 * 0.15**2
    for tau, onset in ((0.0, 1e-3), (0.34, np.inf)):
        depth, force, free = stall(fit, 1500.0, np.full(11, 0.3), np.full(11, tau), onset, k_r)
        assert np.all(force == 0.0)
        # only the free dead band F_a / k is left
        assert depth[-1] == pytest.approx(20e-3 - 0.3 / 1500.0, abs=20e-3 / 255)
        np.testing.assert_array_equal(depth, free)


def test_stall_gets_worse_with_friction_and_better_with_stiffness():
    from agile_core.deviation import stall

    fit, onset = _fit([20.0]), 4e-3
    depth_tau = [stall(fit, 1000.0, np.array([0.3]), np.array([t]), onset, 22.5)[0][0] for t in (0.2, 0.3, 0.5, 1.0)]
    assert np.all(np.diff(depth_tau) <= 0) and depth_tau[-1] < depth_tau[0]
    depth_k = [stall(fit, k, np.array([0.3]), np.array([0.4]), onset, k * 0.0225)[0][0] for k in (600, 1000, 3000)]
    assert np.all(np.diff(depth_k) >= 0) and depth_k[-1] > depth_k[0]


def test_contact_force_only_inside_the_fit():
    from agile_core.deviation import physical_realization

    fit = _fit([-10.0, -1.0, 0.5, 10.0, 20.0])
    r = physical_realization(1500.0, 0.1e-3, 0.3e-3, 0.1e-3, np.zeros(5), 2000.0, fit=fit,
                             axial_friction_n=np.full(5, 0.3), tilt_friction_nm=np.full(5, 0.05))
    assert r.dx_m[0] == r.dx_m[1] == 0.0
    assert np.all(r.dx_m[2:] > 0)


def test_a_robot_that_jams_wins_no_outcome_draw():
    """Success first, as the physics ranks: a stall beyond the tolerance is no outcome to win with."""
    from agile_core.deviation import outcome_samples, physical_realization

    fit = _fit(np.linspace(0, 20, 8))
    kw = dict(repeatability_m=0.1e-3, localization_m=0.3e-3, radial_clearance_m=0.1e-3, trail_m=np.zeros(8),
              k_ref_n_per_m=1000.0, fit=fit, axial_friction_n=np.full(8, 0.3))
    # trailing tilt 0.037 rad >> the bore's c / D = 0.01: two-point contact early, and it jams
    soft = physical_realization(600.0, tilt_friction_nm=np.full(8, 0.5), tilt_rad=0.037, **kw)
    firm = physical_realization(2000.0, tilt_friction_nm=np.full(8, 0.05), tilt_rad=0.001, **kw)
    assert soft.sources["predicted_success"] == 0.0 and firm.sources["predicted_success"] == 1.0
    assert soft.sources["stall_short_mm"] > 2.0 and soft.offset_m is None  # the offset is set with the path's axis
    s = outcome_samples(["soft", "firm"], [soft, firm], "physical")
    assert not np.isfinite(s["soft"]).any() and np.isfinite(s["firm"]).all()


def _rayleigh_interference(sigma, c):
    """E[max(0, R - c)] for a Rayleigh R of scale sigma: sigma sqrt(2 pi) Phi(-c / sigma)."""
    from scipy.special import ndtr

    return sigma * np.sqrt(2.0 * np.pi) * ndtr(-c / sigma)


def test_expected_interference_matches_a_monte_carlo_rayleigh():
    from agile_core.deviation import expected_interference_offset_m

    rng = np.random.default_rng(0)
    for sigma, c in ((0.3e-3, 0.1e-3), (0.05e-3, 0.1e-3), (1e-3, 0.0)):
        e = rng.normal(0.0, sigma, (400_000, 2))
        mc = np.maximum(0.0, np.linalg.norm(e, axis=1) - c).mean()
        assert _rayleigh_interference(sigma, c) == pytest.approx(mc, rel=0.02, abs=1e-9)
        assert expected_interference_offset_m([0.0], sigma, c)[0] == pytest.approx(mc, rel=0.02, abs=1e-9)


def test_joint_friction_comes_from_robosuite_and_the_yaml_and_is_never_silent(paper_robots):
    from agile_core.deviation import joint_frictionloss_nm

    specs, models = paper_robots
    np.testing.assert_allclose(joint_frictionloss_nm(specs["ur5e"], models["ur5e"]), 0.01)  # its robot.xml
    np.testing.assert_allclose(joint_frictionloss_nm(specs["panda"], models["panda"]), 0.1)  # robosuite's default

    class Bare:  # a robot model that cannot tell
        joint_names = ["a", "b"]

    yaml_spec = specs["panda"].model_copy(update={"joint_frictionloss_nm": [0.2, 0.3]})
    np.testing.assert_allclose(joint_frictionloss_nm(yaml_spec, Bare()), [0.2, 0.3])
    with pytest.raises(ValueError, match="robot 'panda'.*joint_frictionloss_nm: \\[...\\]"):
        joint_frictionloss_nm(specs["panda"], Bare())
    assert joint_frictionloss_nm(specs["panda"], Bare(), required=False) is None  # the caller's fallback


def test_physical_model_on_real_paths_uses_the_posture(paper_robots):
    """The friction force is read at each posture of the solved path; UR5e's is a tenth of Panda's."""
    from agile_core.cell import Cell

    run = Cell().run("peg_in_hole")
    from agile_core.cell import task_fit

    run_fit = task_fit(run.task, run.task.nominal_path(), run.task.clearance_m, run.T_world_part)
    real = realize_details([r.spec for r in run.robots], run.paths, run.models, "physical", localization_m=0.3e-3,
                           clearance_m=run.task.clearance_m, fit=run_fit)
    F = {r.spec.name: x.sources["axial_friction_n"] for r, x in zip(run.robots, real)}
    tau = {r.spec.name: x.sources["tilt_friction_nm"] for r, x in zip(run.robots, real)}
    assert F["ur5e"].max() < 0.2 * F["panda"].min() and tau["ur5e"][-1] < 0.2 * tau["panda"][-1]
    assert np.ptp(F["panda"]) > 0  # it varies along the path with the posture
    tilt = {r.spec.name: x.sources["tilt_rad"] for r, x in zip(run.robots, real)}
    assert tilt["ur5e"] < 0.2 * tilt["panda"] and tilt["panda"] < 0.02  # rad
    for r, x in zip(run.robots, real):
        assert np.all(x.sources["lateral_force_n"][run_fit.depth_m <= 0] == 0)  # nothing touches above the mouth


@pytest.mark.parametrize("task", ["peg_in_hole", "connector_insertion"])
def test_the_stall_meets_the_friction_moment_that_tilts_the_tool(paper_robots, task):
    """One friction balance: the tilt the tool trails going in is the friction moment over the rotational
    stiffness, and the couple the walls must supply past the onset is that moment less the spring's share,
    k_r (θ₀ − c/ℓ): zero exactly at the onset (it was a separate 'tilt friction', which put the onset of
    two-point contact and the onset of its couple at different depths)."""
    from agile_core.cell import Cell, task_fit
    from agile_core.deviation import ROT_LEVER_M, _two_point_resistance

    run = Cell().run(task)
    fit = task_fit(run.task, run.task.nominal_path(), run.task.clearance_m, run.T_world_part)
    real = realize_details([r.spec for r in run.robots], run.paths, run.models, "physical", localization_m=0.3e-3,
                           clearance_m=run.task.clearance_m, fit=fit)
    for r, x in zip(run.robots, real):
        k_r = r.spec.stiffness_n_per_m * ROT_LEVER_M**2
        tau, tilt = float(x.sources["tilt_friction_nm"][-1]), float(x.sources["tilt_rad"])
        assert tau == pytest.approx(k_r * tilt, rel=1e-9), r.spec.name
        onset = fit.diametral_clearance_m / tilt
        depth = np.array([0.99, 1.01]) * onset
        before, after = _two_point_resistance(fit, tau, k_r, depth)
        assert before == 0.0 and after > 0.0, r.spec.name


def test_outcome_samples_share_the_localization_error():
    from agile_core.deviation import outcome_samples, physical_realization

    r = [physical_realization(k, 0.1e-3, 0.3e-3, 0.1e-3, np.array([0.0]), 2000.0) for k in (1000.0, 2000.0)]
    s = outcome_samples(["a", "b"], r, "physical")
    # same errors (zero repeatability-friction differences aside): b presses twice as hard in most draws
    ratio = s["b"][s["a"] > 0.05] / s["a"][s["a"] > 0.05]
    assert np.median(ratio) == pytest.approx(2.0, rel=0.2)
    np.testing.assert_allclose(s["a"].mean(), r[0].sources["hold_force_n"][0], rtol=0.05)


@pytest.fixture(scope="module")
def paper_robots():
    specs = {s.name: s for s in (load_robot_file(p) for p in ROBOT_YAMLS)}
    return specs, {n: RobosuiteRobot(s) for n, s in specs.items()}


def test_interference_with_a_trail_matches_a_monte_carlo_rice():
    from agile_core.deviation import expected_interference_offset_m

    rng = np.random.default_rng(1)
    for mu, sigma, c in ((0.25e-3, 0.3e-3, 0.1e-3), (0.6e-3, 0.05e-3, 0.1e-3), (0.0, 0.3e-3, 0.1e-3)):
        e = rng.normal(0.0, sigma, (400_000, 2)) + [mu, 0.0]
        mc = np.maximum(0.0, np.linalg.norm(e, axis=1) - c).mean()
        assert expected_interference_offset_m([mu], sigma, c)[0] == pytest.approx(mc, rel=0.02)
    assert expected_interference_offset_m([0.0], 0.3e-3, 0.1e-3)[0] == pytest.approx(
        _rayleigh_interference(0.3e-3, 0.1e-3), rel=2e-3)


# -- the seat (a part localized too close along the axis) and the friction's lag at the hold -----------------
def test_expected_seat_force_matches_a_monte_carlo_of_the_normal():
    """E[max(a, k (z - m))], z ~ N(0, σ²), against scipy's normal sampled directly (not the closed form)."""
    from scipy.stats import norm

    from agile_core.deviation import expected_seat_force_n

    z = norm(scale=0.3e-3).rvs(size=1_000_000, random_state=3)
    for k, m, a in ((2000.0, 0.0, 0.0), (1500.0, 0.2e-3, 0.0), (1500.0, 0.1e-3, 0.4), (600.0, 5e-3, 0.0)):
        mc = np.maximum(a, k * (z - m)).mean()
        got = expected_seat_force_n(k, 0.3e-3, np.array([m]), a)[0]
        assert got == pytest.approx(mc, rel=5e-3, abs=1e-6), (k, m, a)
    # nothing stops the object (a through-hole): no seat force; no error: the stall's push alone
    assert expected_seat_force_n(2000.0, 0.3e-3, np.array([np.inf]))[0] == 0.0
    assert expected_seat_force_n(2000.0, 0.0, np.array([0.0]), 0.25)[0] == 0.25


def test_seat_force_only_at_the_end_of_the_fit_and_only_with_a_seat():
    from dataclasses import replace

    from agile_core.deviation import physical_realization

    fit = _fit(np.linspace(0.0, 20.0, 41))
    kw = dict(k_n_per_m=2000.0, repeatability_m=0.1e-3, localization_m=0.3e-3, radial_clearance_m=0.1e-3,
              trail_m=np.zeros(41), k_ref_n_per_m=2000.0)
    seated = physical_realization(**kw, fit=fit).sources
    through = physical_realization(**kw, fit=replace(fit, seat_gap_m=np.inf)).sources
    assert seated["seat_force_n"][-1] == pytest.approx(2000.0 * seated["lateral_sigma_mm"][-1] * 1e-3 / np.sqrt(2 * np.pi))
    assert seated["seat_force_n"][:-4].max() < 1e-6  # 2 mm and more above the seat: no part sits that close
    assert np.all(through["seat_force_n"] == 0.0)
    assert seated["hold_force_n"][-1] > through["hold_force_n"][-1] == pytest.approx(through["lateral_force_n"][-1])


def test_per_run_hold_force_is_wall_and_seat_in_quadrature():
    from agile_core.deviation import hold_force_n, physical_realization

    r = physical_realization(2000.0, 0.0, 0.3e-3, 0.1e-3, np.zeros(3), 2000.0, fit=_fit([0.0, 10.0, 20.0]))
    got = hold_force_n(r, np.array([[0.05e-3, 0.0], [0.0, 0.35e-3], [0.35e-3, 0.0], [-0.35e-3, 0.0]]),
                      np.array([0.2e-3, 0.2e-3, -0.2e-3, 0.0]))
    np.testing.assert_allclose(got, [0.4, np.hypot(0.5, 0.4), 0.5, 0.5])


def test_the_friction_lag_at_the_hold_raises_the_force_and_costs_draws():
    """Where the path left the joints in their dead band (the stick-slip's lag across the axis) is a
    deterministic offset of the tip at the hold: a longer lag, a higher expected hold force; against an arm
    with the same stiffness and errors and no lag, fewer draws won; the draws' mean is the expected force."""
    from agile_core.deviation import best_outcome_probability, outcome_samples, physical_realization

    kw = dict(k_n_per_m=1500.0, repeatability_m=0.0, localization_m=0.3e-3, radial_clearance_m=0.1e-3,
              k_ref_n_per_m=1500.0)
    lags = (0.0, 0.1e-3, 0.3e-3, 0.6e-3)
    r = [physical_realization(**kw, trail_m=np.array([[lag, 0.0]])) for lag in lags]
    assert np.all(np.diff([x.dx_m[0] for x in r]) > 0)
    s = outcome_samples(["clean", "lagged"], [r[0], r[2]], "physical")
    for d, x in zip(s.values(), (r[0], r[2])):
        assert d.mean() == pytest.approx(x.sources["hold_force_n"][0], rel=0.05)
    p = best_outcome_probability(np.stack([s["clean"], s["lagged"]]), tie=1e-3)
    assert p[0] > 0.6 > 0.4 > p[1] > 0.05  # better, not certain: the lag also moves some parts' errors back


def test_stall_depths_solve_the_same_balance_as_stall_per_command():
    """The per-draw stall (thresholds and a search) equals the per-point grid balance on random fits."""
    from agile_core.deviation import Fit, stall, stall_depths

    rng = np.random.default_rng(0)
    for _ in range(200):
        D = rng.uniform(5e-3, 25e-3)
        cmd = rng.uniform(0.0, D, 40)
        fit = Fit(cmd, D, rng.uniform(0.02e-3, 0.2e-3), 2e-3)
        k, F_a, tau = rng.uniform(300, 5000), rng.uniform(0, 0.6), rng.uniform(0, 1.0)
        onset = rng.uniform(0.5e-3, 30e-3) if rng.random() < 0.8 else np.inf
        depth, force, _ = stall(fit, k, np.full(40, F_a), np.full(40, tau), onset, 0.0225 * k)
        d2, f2 = stall_depths(fit, k, F_a, tau, onset, 0.0225 * k, cmd)
        np.testing.assert_allclose(d2, depth)
        np.testing.assert_allclose(f2, force)


def test_a_marginal_stall_jams_on_some_parts_not_all():
    """A part localized closer pushes the peg deeper: near the tolerance the jam is a share of parts, and that
    share falls as the localization error's spread lets more parts sit close enough."""
    from agile_core.deviation import ROT_LEVER_M, Fit, stall, success_probability

    fit = Fit(np.array([20e-3]), 20e-3, 0.1e-3, 2e-3)
    k, F_a, tau, onset = 1500.0, 0.3, 0.47, 8e-3
    k_rot = k * ROT_LEVER_M**2
    short = 20e-3 - stall(fit, k, np.array([F_a]), np.array([tau]), onset, k_rot)[0][0]
    p = [success_probability(fit, k, F_a, tau, onset, k_rot, s) for s in (0.0, 0.1e-3, 0.3e-3, 0.6e-3)]
    assert 2e-3 < short < 2.5e-3 and p[0] == 0.0  # at the measured pose it stops just beyond the tolerance
    assert 0.0 < p[1] < p[2] < p[3] < 0.5, p
    # a little more tilt friction: it stops inside the tolerance on the measured part, and jams on some others
    q = success_probability(fit, k, F_a, 0.455, onset, k_rot, 0.3e-3)
    assert 0.5 < q < 1.0


def test_friction_terms_use_the_controllers_inertia_weighted_split():
    """J̄ᵀ = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹: a square J (6 dof) gives the same wrench for any inertia; a redundant one
    (7 dof) does not, and a null-space torque reaches the tip with no wrench at all. The dead band along a
    motion (friction_terms) is the virtual work of the sliding friction's wrench along it."""
    from agile_core.deviation import friction_terms
    from agile_core.task_space import task_split

    def sliding_wrench(J, f, u, M=None):
        MinvJt, A = task_split(J, M)
        v = np.zeros((1, 6, 1))
        v[0, :3, 0] = u[0]
        tau = f[None, :, None] * np.sign(MinvJt @ np.linalg.solve(A, v))
        return np.linalg.solve(A, np.swapaxes(MinvJt, 1, 2) @ tau)[:, :, 0]

    rng = np.random.default_rng(4)
    u = np.array([[0.0, 0.0, -1.0]])
    for dof in (6, 7):
        J = rng.normal(size=(1, 6, dof))
        A = rng.normal(size=(dof, dof))
        M = (A @ A.T + dof * np.eye(dof))[None]
        f = rng.uniform(0.01, 0.2, dof)
        w_I, w_M = sliding_wrench(J, f, u), sliding_wrench(J, f, u, M)
        np.testing.assert_allclose(sliding_wrench(J, f, u, np.eye(dof)[None]), w_I)
        if dof == 6:
            np.testing.assert_allclose(w_M, w_I, rtol=1e-6, atol=1e-9)
        else:
            assert not np.allclose(w_M, w_I, rtol=1e-3)
            MinvJt, Lam_inv = task_split(J, M)
            null = np.eye(dof) - J[0].T @ np.linalg.solve(Lam_inv[0], MinvJt[0].T)  # N = I − Jᵀ J̄ᵀ
            tau = null @ rng.normal(size=dof)
            np.testing.assert_allclose(np.linalg.solve(Lam_inv[0], MinvJt[0].T @ tau), 0.0, atol=1e-9)
        F = friction_terms(J, f, u[:, None], M)
        assert F[0, 0] == pytest.approx(w_M[0, :3] @ u[0], rel=1e-9)


def test_a_panda_moved_round_the_part_keeps_its_score_on_the_straight_screw():
    """docs/physics_variants' Pandas at 60, 120 and 150 degrees round the part hold the screw with the shipped
    Panda's posture relative to their bases (physics: 0.38-0.45 N against 0.45 N over 40 runs); the friction's
    dead band must turn with the arm, not with the cell's x and y axes (it did: 0.87 N against 0.64 N)."""
    from pathlib import Path

    from agile_core.cell import Cell

    names = ["panda", "panda_yaw60", "panda_yaw120", "panda_yaw150"]
    run = Cell(names, [Path(__file__).resolve().parents[1] / "docs" / "physics_variants"]).run("screwing")
    dx = {c.name: c.dx_m for c in run.candidates}
    G = {s.name: s.score for s in run.scores}
    for name in names[1:]:
        np.testing.assert_allclose(dx[name], dx["panda"], rtol=1e-6, err_msg=name)
        assert G[name] == pytest.approx(G["panda"], rel=1e-3), G

"""The controller's quasi-static stick-slip (agile_core.stick_slip): the joints the path barely turns stick."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from agile_core import stick_slip
from agile_core.stick_slip import _active_set, _coordinate_descent, _lasso, _rotvec
from conftest import robot_yaml


def _energy(K, tau, f, x):
    return 0.5 * x @ K @ x - tau @ x + f @ np.abs(x)


def _scipy_minimum(K, tau, f):
    """The same minimum by a general bound-constrained minimizer: d = u − v with u, v >= 0 makes it smooth."""
    n = len(tau)

    def fun(z):
        d = z[:n] - z[n:]
        g = K @ d - tau
        return 0.5 * d @ K @ d - tau @ d + f @ z[:n] + f @ z[n:], np.concatenate([g + f, -g + f])

    res = minimize(fun, np.zeros(2 * n), jac=True, method="L-BFGS-B", bounds=[(0, None)] * (2 * n),
                   options={"ftol": 1e-16, "gtol": 1e-13, "maxiter": 100000, "maxcor": 30})
    return res.x[:n] - res.x[n:]


def _assert_optimal(K, tau, f, d):
    """The KKT conditions: a still joint's push is inside its band, a moving one's is exactly the band."""
    g = tau - K @ d
    still = d == 0
    assert np.all(np.abs(g[still]) <= f[still] + 1e-9)
    np.testing.assert_allclose(g[~still], f[~still] * np.sign(d[~still]), atol=1e-9)


def _problem(rng, dof, band=(0.05, 0.8)):
    A = rng.normal(size=(dof, dof))
    K = A @ A.T + 0.5 * np.eye(dof)
    return K, rng.normal(size=dof), rng.uniform(*band, dof)


@pytest.mark.parametrize("dof", range(1, 8))
def test_each_step_is_the_least_spring_energy_plus_friction_work(dof):
    """The active set finds the minimum of ½ dᵀKd − τᵀd + Σ f|d| (checked against a general minimizer and the
    KKT conditions) from any warm start, by itself, and a joint whose push is inside its band stays exactly
    still."""
    rng = np.random.default_rng(dof)
    mixed = 0
    for _ in range(20):
        K, tau, f = _problem(rng, dof)
        ref = _scipy_minimum(K, tau, f)
        for start in (np.zeros(dof), rng.normal(size=dof), ref, -ref):
            d = _lasso(K, tau, f, start)
            d_set, settled = _active_set(K, tau, f, start)
            assert settled and np.array_equal(d, d_set)  # the active set's own answer, not the fallback's
            _assert_optimal(K, tau, f, d)
            assert _energy(K, tau, f, d) <= _energy(K, tau, f, ref) + 1e-12
            np.testing.assert_allclose(d, ref, atol=1e-6)
        mixed += 0 < np.count_nonzero(d) < dof
    assert dof == 1 or mixed >= 5  # the random problems mix stuck and sliding joints


@pytest.mark.parametrize("dof", [1, 6, 7])
def test_all_joints_stick_or_all_slide(dof):
    """Bands wider than every push: nothing moves, exactly, whatever the warm start. No friction: the spring's
    own step K⁻¹τ. Bands that small: every joint slides, with its band against it."""
    rng = np.random.default_rng(10 + dof)
    for _ in range(10):
        K, tau, _ = _problem(rng, dof)
        wide = np.abs(tau) + rng.uniform(0.01, 1.0, dof)  # |τ_j| < f_j at d = 0
        for start in (np.zeros(dof), rng.normal(size=dof)):
            assert np.all(_lasso(K, tau, wide, start) == 0.0)
        np.testing.assert_allclose(_lasso(K, tau, np.zeros(dof), rng.normal(size=dof)), np.linalg.solve(K, tau),
                                   atol=1e-12)
        small = np.full(dof, 1e-6)
        d = _lasso(K, tau, small, np.zeros(dof))
        assert np.all(d != 0)
        _assert_optimal(K, tau, small, d)
        np.testing.assert_allclose(d, np.linalg.solve(K, tau - small * np.sign(d)), atol=1e-12)


def test_a_search_that_does_not_settle_falls_back_to_coordinate_descent(monkeypatch):
    """Cut to one step the active set cannot finish; the coordinate descent then gives the same optimum."""
    rng = np.random.default_rng(7)
    K, tau, f = _problem(rng, 7)
    exact = _lasso(K, tau, f, np.zeros(7))
    monkeypatch.setattr(stick_slip, "ACTIVE_SET_STEPS", 1)
    d = _lasso(K, tau, f, np.zeros(7))
    _assert_optimal(K, tau, f, d)
    np.testing.assert_allclose(d, exact, atol=1e-9)
    np.testing.assert_allclose(_coordinate_descent(K, tau, f, np.zeros(7)), exact, atol=1e-9)


def test_the_rotation_vector_is_scipys_at_every_angle():
    """The closed form is scipy's ``Rotation.from_matrix(R).as_rotvec()``, near 0 and near π too; at π, where
    ±axis are the same rotation, it is still the rotation R."""
    rng = np.random.default_rng(5)
    axes = rng.normal(size=(40, 3))
    axes = np.concatenate([axes / np.linalg.norm(axes, axis=1, keepdims=True), np.eye(3), -np.eye(3)])
    angles = [0.0, 1e-12, 1e-7, 9.99e-4, 1e-3, 1.001e-3, 0.3, 2.0, np.pi - 1e-3, np.pi - 1e-9, np.pi]
    Rs = [Rotation.from_rotvec(a * u).as_matrix() for a in angles for u in axes]
    Rs += list(Rotation.random(500, random_state=6).as_matrix())
    for R in Rs:
        mine, ref = _rotvec(R), Rotation.from_matrix(R).as_rotvec()
        np.testing.assert_allclose(Rotation.from_rotvec(mine).as_matrix(), R, atol=1e-12)
        if np.linalg.norm(ref) < np.pi - 1e-6:
            np.testing.assert_allclose(mine, ref, rtol=1e-12, atol=1e-15)
        else:
            assert abs(np.linalg.norm(mine) - np.pi) < 1e-6


def test_the_path_is_the_converged_coordinate_descents(monkeypatch):
    """Along the shipped Panda's peg path the exact steps give the tip lag and turn of a coordinate descent run
    to convergence (60 sweeps a solve, as it was before the active set, left up to 0.04 mrad and 5 µm)."""
    from agile_core import deviation
    from agile_core.cell import Cell

    run = Cell(["panda"]).run("peg_in_hole")
    spec, rm, path = run.robots[0].spec, run.models[0], run.paths[0]
    args = (path.q, rm.fk, rm.jacobian_world, rm.joint_inertia_kgm2,
            np.linalg.inv(path.T_world_flange[0]) @ path.T_world_object[0], spec.stiffness_n_per_m,
            deviation.ROT_LEVER_M, deviation.joint_frictionloss_nm(spec, rm))
    lag, turn = stick_slip.quasi_static_path(*args)
    monkeypatch.setattr(stick_slip, "_lasso", lambda K, tau, f, start: _coordinate_descent(K, tau, f, start, 100000))
    lag_cd, turn_cd = stick_slip.quasi_static_path(*args)
    assert np.abs(turn).max() > 1e-3  # the friction turns the tool (mrad), so the comparison means something
    np.testing.assert_allclose(lag, lag_cd, atol=1e-10)
    np.testing.assert_allclose(turn, turn_cd, atol=1e-9)


@pytest.mark.parametrize("pos, yaw, inserts", [((0.0, -0.6, 0.0), 90, False), ((-0.519615, -0.3, 0.0), 30, True)])
def test_where_the_panda_stands_decides_the_jam_as_in_the_physics(tmp_path, pos, yaw, inserts):
    """A Panda at 900 N/m jams on the peg in 8 of 8 physics runs at the shipped Panda's base pose and inserts in
    8 of 8 standing 60° further round the part (docs/physics.md §8): at the second pose the path barely turns
    joints 1 and 7, which stick, and the tool trails 9-12 mrad of tilt instead of 16-18 (the bore admits 10)."""
    from agile_core.cell import Cell

    (tmp_path / "p.yaml").write_text(robot_yaml(name="p900", k=900, pos=pos, yaw=yaw))
    run = Cell(["p900"], [tmp_path]).run("peg_in_hole")
    jam = any("jam" in r for r in run.report.robots[0].reasons)
    assert jam is not inserts, run.report.robots[0].reasons

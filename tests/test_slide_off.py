"""The slide-off of a tip landing on a ledge at speed (agile_core.slide_off): Routh's impact against a direct
integration, its limits, its scaling, and the physics' own catch threshold on the connector's lip."""

from __future__ import annotations

import numpy as np
import pytest

from agile_core.slide_off import excursion_m, impact_velocity_m_per_s, slide_off_m

AXIS = np.array([0.0, 0.0, -1.0])  # into the part: down
LATERAL = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _mobility(coupling: float, m_axial: float = 7.0, m_lateral: float = 8.0) -> np.ndarray:
    """(3, 3) a tip mobility (1/kg) whose axial impulse throws the tip along x by ``coupling`` per unit axial."""
    W = np.diag([1.0 / m_lateral, 1.0 / m_lateral, 1.0 / m_axial])
    W[0, 2] = W[2, 0] = coupling / m_axial
    assert np.all(np.linalg.eigvalsh(W) > 0)
    return W


def _integrated_impact(W: np.ndarray, v: float, mu: float) -> np.ndarray:
    """The tip's lateral velocity after landing on a floor, by direct integration: mass Λ = W⁻¹ pressed into a
    stiff penalty floor with regularized Coulomb friction until its normal velocity is spent (the compression
    phase: an inelastic impact; nothing else acts in the few ms it lasts)."""
    Lam = np.linalg.inv(W)
    x, xd = np.zeros(3), np.array([0.0, 0.0, -v])  # the floor at z = 0; the tip arrives moving down
    k_c, dt, eps = 1e7, 1e-7, 1e-7
    while xd[2] < 0:
        fn = k_c * max(0.0, -x[2])
        slip = xd[:2]
        ft = -mu * fn * slip / max(np.linalg.norm(slip), eps)
        xd = xd + dt * np.linalg.solve(Lam, np.array([ft[0], ft[1], fn]))
        x = x + dt * xd
    return xd[:2]


def test_a_point_mass_lands_without_a_sideways_throw():
    W = np.eye(3) / 5.0
    assert np.all(impact_velocity_m_per_s(W, AXIS, LATERAL, 0.01, 0.3) == 0.0)
    assert np.all(slide_off_m(W, AXIS, LATERAL, 0.01, 0.3, 2000.0) == 0.0)


@pytest.mark.parametrize("coupling", [-0.64, 0.4, 0.9])
def test_routh_s_impact_matches_a_direct_integration(coupling):
    """Inelastic along the axis, Coulomb across it: the lateral velocity the ledge leaves, against a stiff
    penalty contact integrated in time (within 5 %)."""
    W = _mobility(coupling)
    u = impact_velocity_m_per_s(W, AXIS, LATERAL, 0.01, 0.3)
    ref = _integrated_impact(W, 0.01, 0.3)
    assert np.linalg.norm(u) > 1e-3
    np.testing.assert_allclose(u, ref, atol=0.05 * np.linalg.norm(ref))


def test_friction_that_can_hold_the_tip_stops_the_throw_and_the_throw_follows_the_coupling():
    W = _mobility(-0.64)
    assert np.all(impact_velocity_m_per_s(W, AXIS, LATERAL, 0.01, 5.0) == 0.0)  # inside the friction cone
    u = impact_velocity_m_per_s(W, AXIS, LATERAL, 0.01, 0.3)
    assert u[0] < 0 and abs(u[1]) < 1e-12  # an axial stop throws the tip along x the way the coupling says
    assert impact_velocity_m_per_s(_mobility(0.64), AXIS, LATERAL, 0.01, 0.3)[0] > 0
    assert np.linalg.norm(impact_velocity_m_per_s(W, AXIS, LATERAL, 0.01, 0.0)) > np.linalg.norm(u)


def test_the_slide_off_is_linear_in_the_speed_and_falls_as_one_over_root_stiffness():
    W = _mobility(-0.64)
    s = {(v, k): np.linalg.norm(slide_off_m(W, AXIS, LATERAL, v, 0.3, k))
         for v in (0.005, 0.01, 0.02) for k in (400.0, 1600.0)}
    assert s[(0.01, 400.0)] == pytest.approx(2 * s[(0.005, 400.0)]) == pytest.approx(0.5 * s[(0.02, 400.0)])
    assert s[(0.01, 400.0)] == pytest.approx(2 * s[(0.01, 1600.0)])
    assert np.all(excursion_m(np.zeros(2), W, AXIS, LATERAL, 400.0) == 0.0)


def test_the_excursion_is_the_critically_damped_peak_on_the_mass_with_the_axis_held():
    """A spring k and critical damping on the tip's mass along u with the axis blocked (the mobility with the
    axial row eliminated): integrated, its peak is the formula's."""
    W = _mobility(-0.64)
    u = np.array([-0.004, 0.0])
    W_red = W[:2, :2] - np.outer(W[:2, 2], W[2, :2]) / W[2, 2]
    m = 1.0 / W_red[0, 0]
    k = 1000.0
    c = 2.0 * np.sqrt(k * m)
    x, xd, peak, dt = 0.0, u[0], 0.0, 1e-5
    for _ in range(200000):
        xd += dt * (-k * x - c * xd) / m
        x += dt * xd
        peak = min(peak, x)
    np.testing.assert_allclose(excursion_m(u, W, AXIS, LATERAL, k)[0], peak, rtol=1e-3)


@pytest.mark.slow
def test_the_ur5e_slides_off_the_connector_s_lip_where_the_physics_does():
    """The physics' own catch threshold along +x on the connector's latch lip (part error set, bisected to
    10 µm): the UR5e, whose joints barely rub, is stopped only 0.64 mm over, 0.15 mm past where the quasi-static
    probe puts the lip's edge; the model's slide-off puts it within 0.05 mm of the physics."""
    from pathlib import Path

    from agile_core.cell import Cell, task_fit
    from agile_core.deviation import realize_details
    from agile_physics import simulate as sim
    from agile_physics.noise import RunErrors

    root = Path(__file__).resolve().parents[1]
    run = Cell(["ur5e"], [root / "docs" / "physics_variants"]).run("connector_insertion")
    fit = task_fit(run.task, run.task.nominal_path(), run.task.clearance_m, run.T_world_part)
    (real,) = realize_details([r.spec for r in run.robots], run.paths, run.models, "physical",
                              localization_m=0.3e-3, clearance_m=run.task.clearance_m, fit=fit)
    src = real.sources
    L = fit.ledges
    ux = np.array([1.0, 0.0])
    rows = L.normals @ ux > 1e-9

    def model_threshold(slide: bool) -> float:
        lag = src["moving_lag_xy_mm"] * 1e-3
        back = np.maximum(0.0, -np.sum(src["slide_off_xy_mm"][L.path_index] * 1e-3 * L.normals, axis=1))
        reach = np.sum(lag[L.path_index] * L.normals, axis=1) - L.support_m - (back if slide else 0.0)
        return float(np.min(-reach[rows] / (L.normals[rows] @ ux)))

    def caught(e_m: float, monkeypatch) -> bool:
        T = np.eye(4)
        T[0, 3] = -e_m  # the part sits e_m toward -x: the plug is e_m toward +x of it
        monkeypatch.setattr(sim, "sample_run_errors", lambda *a, **k: RunErrors(np.zeros(3), T))
        out = sim.simulate_robot(run.task, run.robots[0].spec, run.models[0], run.T_world_part, runs=1,
                                 robot_path=run.paths[0])
        return not out.runs[0].success

    with pytest.MonkeyPatch.context() as mp:
        lo, hi = 0.3e-3, 1.0e-3
        assert not caught(lo, mp) and caught(hi, mp)
        while hi - lo > 0.01e-3:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if caught(mid, mp) else (mid, hi)
    physics = 0.5 * (lo + hi)
    assert physics - model_threshold(False) > 0.1e-3  # the quasi-static probe alone misses the slide
    assert abs(physics - model_threshold(True)) < 0.05e-3, (physics, model_threshold(True))


def test_a_robot_model_without_joint_inertia_keeps_the_quasi_static_catch_and_says_so():
    """The documented fallback: no ``joint_inertia_kgm2(q)``, no mobility, so no slide-off; the reason is printed."""
    from pathlib import Path

    from agile_core.cell import Cell, task_fit
    from agile_core.deviation import NO_SLIDE_NOTE, realize_details

    class NoInertia:
        def __init__(self, model):
            self._model = model

        def __getattr__(self, name):
            if name == "joint_inertia_kgm2":
                raise AttributeError(name)
            return getattr(self._model, name)

    root = Path(__file__).resolve().parents[1]
    run = Cell(["ur5e"], [root / "docs" / "physics_variants"]).run("connector_insertion")
    fit = task_fit(run.task, run.task.nominal_path(), run.task.clearance_m, run.T_world_part)
    kw = dict(localization_m=0.3e-3, clearance_m=run.task.clearance_m, fit=fit)
    specs = [r.spec for r in run.robots]
    (full,) = realize_details(specs, run.paths, run.models, "physical", **kw)
    bare_specs = [s.model_copy(update={"name": "ur5e_without_inertia"}) for s in specs]  # its own cache entries
    (bare,) = realize_details(bare_specs, run.paths, [NoInertia(m) for m in run.models], "physical", **kw)
    assert "slide_off_xy_mm" in full.sources and "slide_off_xy_mm" not in bare.sources
    assert NO_SLIDE_NOTE in bare.sources["note"] and NO_SLIDE_NOTE not in full.sources.get("note", "")
    assert bare.sources["caught_share"][-1] > 1.5 * full.sources["caught_share"][-1] > 0


def test_the_cell_s_clock_is_a_smoothstep_whose_rate_is_its_derivative():
    """agile_core.path_timing: the physics runs the path through the smoothstep; the model reads the speed a
    ledge is met at from its rate (0 at both ends, 1.5 halfway), the numerical derivative of the same map."""
    from agile_core.path_timing import smoothstep_rate, smoothstep_time_s

    T = 5.0
    clock = np.linspace(0.0, T, 200001)
    tau = smoothstep_time_s(clock, T)
    assert tau[0] == 0.0 and tau[-1] == pytest.approx(T) and np.all(np.diff(tau) >= 0)
    numeric = np.gradient(tau, clock)
    probe = np.linspace(0.2, 4.8, 9)
    np.testing.assert_allclose(smoothstep_rate(probe, T), np.interp(probe, tau, numeric), rtol=1e-4)
    assert smoothstep_rate(0.5 * T, T) == pytest.approx(1.5)
    assert smoothstep_rate(0.0, T) == pytest.approx(0.0, abs=1e-12)

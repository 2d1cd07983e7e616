"""A tool that trails a tilt meets a round bore with its section at the mouth as well as its tip: the tip's
room is the lens of two disks (agile_core.deviation.tilted_fit_distance_m), and the wall's hold grows with
the tilt. Checked against a brute-force nearest point and, per run, against the physics."""

import numpy as np
import pytest

from agile_core.deviation import (
    expected_interference_offset_m,
    expected_tilted_interference_m,
    tilted_fit_distance_m,
)

C_R = 0.1e-3


def _nearest_in_lens(x, s, r, n=401):
    """Brute force: the distance from x to the nearest grid point with |p| <= r and |p + s| <= r."""
    g = np.stack(np.meshgrid(np.linspace(-r, r, n), np.linspace(-r, r, n)), -1).reshape(-1, 2)
    inside = (np.linalg.norm(g, axis=1) <= r) & (np.linalg.norm(g + s, axis=1) <= r)
    if not inside.any():
        return np.inf, 0
    return np.min(np.linalg.norm(g[inside] - x, axis=1)), inside.sum()


def test_the_lens_distance_is_the_nearest_point_of_the_region():
    rng = np.random.default_rng(3)
    step = 2 * C_R / 400
    checked = 0
    for _ in range(120):
        s = rng.normal(size=2) * rng.uniform(0.0, 0.9 * C_R)
        x = rng.normal(size=2) * 0.3e-3
        ref, cells = _nearest_in_lens(x, s, C_R)
        if cells < 50:  # a sliver the grid cannot resolve
            continue
        assert tilted_fit_distance_m(x, s, C_R) == pytest.approx(ref, abs=2 * step)
        checked += 1
    assert checked > 100


def test_no_tilt_is_the_round_fit_and_two_point_contact_is_a_point():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(500, 2)) * 0.3e-3
    np.testing.assert_allclose(tilted_fit_distance_m(x, np.zeros(2), C_R),
                               np.maximum(0.0, np.linalg.norm(x, axis=1) - C_R), atol=1e-15)
    s = np.array([0.3e-3, 0.0])  # beyond the diametral clearance: the bore holds the tip at -c_r ŝ
    np.testing.assert_allclose(tilted_fit_distance_m(x, s, C_R), np.linalg.norm(x - [-C_R, 0.0], axis=1))
    # and the lens closes onto that point continuously as the tilt reaches the clearance
    near = tilted_fit_distance_m(x, np.array([2 * C_R * (1 - 1e-9), 0.0]), C_R)
    np.testing.assert_allclose(near, np.linalg.norm(x - [-C_R, 0.0], axis=1), atol=1e-8)


def test_the_expected_interference_grows_with_the_tilt_and_the_spread():
    mu = np.array([[0.05e-3, 0.0]])  # along x, where the two rules take the same nodes
    flat = expected_tilted_interference_m(mu, 0.3e-3, np.zeros((1, 2)), C_R)
    assert flat[0] == pytest.approx(expected_interference_offset_m([0.05e-3], 0.3e-3, C_R)[0], rel=1e-12)
    tilts = [expected_tilted_interference_m(mu, 0.3e-3, np.array([[t, 0.0]]), C_R)[0]
             for t in np.linspace(0.0, 0.3e-3, 11)]
    assert np.all(np.diff(tilts[:7]) > 0)  # up to the diametral clearance, 0.2 mm
    np.testing.assert_allclose(tilts[7:], tilts[7], rtol=1e-9)  # beyond it two-point contact: the stall's part
    sigmas = [expected_tilted_interference_m(mu, s, np.array([[0.12e-3, 0.05e-3]]), C_R)[0]
              for s in (0.05e-3, 0.1e-3, 0.3e-3, 1e-3)]
    assert np.all(np.diff(sigmas) > 0)


@pytest.mark.slow
def test_a_tilted_arm_holds_the_peg_as_the_physics_does_and_did_not_with_a_straight_tool():
    """kinova3_yaw270 (docs/physics_variants) trails 10.6 mrad of tilt into the 20 mm bore without stalling:
    per run, the physics' hold force over the model's for that run's own errors is about 1 with the lens and
    ~1.3 with the tool held straight (the model before the lens)."""
    from pathlib import Path

    from agile_core.cell import Cell, task_fit
    from agile_core.deviation import hold_force_n, realize_details
    from agile_physics.simulate import simulate_robot

    root = Path(__file__).resolve().parents[1]
    run = Cell(["kinova3_yaw270"], [root / "docs" / "physics_variants"]).run("peg_in_hole")
    nominal = run.task.nominal_path()
    fit = task_fit(run.task, nominal, run.task.clearance_m, run.T_world_part)
    (real,) = realize_details([r.spec for r in run.robots], run.paths, run.models, "physical",
                              localization_m=0.3e-3, clearance_m=run.task.clearance_m, fit=fit)
    sim = simulate_robot(run.task, run.robots[0].spec, run.models[0], run.T_world_part, runs=4, seed=0,
                         robot_path=run.paths[0], nominal=nominal)
    R = run.T_world_part[:3, :3]
    straight = {**real.sources}
    straight.pop("mouth_offset_per_m")
    measured, lens, flat = [], [], []
    for x in sim.runs:
        assert x.success
        e = -R @ (np.asarray(x.localization_mm) * 1e-3) + np.asarray(x.robot_offset_mm) * 1e-3
        lateral = (R[:, :2].T @ e + real.sources["trail_xy_mm"][-1] * 1e-3)[None]
        along = np.array([e @ np.asarray(fit.axis_world)])
        measured.append(x.hold_contact_force_n)
        lens.append(hold_force_n(real, lateral, along)[0])
        real.sources, kept = straight, real.sources
        flat.append(hold_force_n(real, lateral, along)[0])
        real.sources = kept
    ratio_lens, ratio_flat = np.mean(measured) / np.mean(lens), np.mean(measured) / np.mean(flat)
    assert 0.85 < ratio_lens < 1.15 < ratio_flat, (ratio_lens, ratio_flat)


@pytest.mark.parametrize("tilt_mrad", [2.0, 6.0, 9.5])
def test_a_tilted_tool_keeps_dx_strictly_increasing_in_every_source_from_0_01_to_5_mm(tilt_mrad):
    """The issue's monotonicity claim with the lens in: at the last point of a 20 mm fit (no stall: no tilt
    friction), Δx rises strictly with the localization error, the repeatability and the friction's lag; a 2×
    shared error gives a larger force at any size, and more than 1.5× once it is not dwarfed by what the tilt
    alone costs (a 9.5 mrad tool 20 mm deep leaves the tip a sliver of the 0.2 mm bore: a floor of its own)."""
    from agile_core.deviation import Fit, physical_realization

    fit = Fit(np.array([20e-3]), 20e-3, C_R, 2e-3, axis_world=np.array([0.0, 0.0, -1.0]),
              seat_gap_m=np.inf)
    base = dict(k_n_per_m=1500.0, repeatability_m=0.1e-3, localization_m=0.3e-3, radial_clearance_m=C_R,
                trail_m=np.array([[0.1e-3, 0.05e-3]]), k_ref_n_per_m=2000.0, fit=fit,
                mouth_offset_per_m=np.array([[tilt_mrad * 1e-3, 0.0]]))
    sweep = np.geomspace(0.01e-3, 5e-3, 30)
    for key in ("localization_m", "repeatability_m"):
        dx = [physical_realization(**{**base, key: v}).dx_m[0] for v in sweep]
        assert np.all(np.diff(dx) > 0), key
    dx = [physical_realization(**{**base, "trail_m": np.array([[v, 0.5 * v]])}).dx_m[0] for v in sweep]
    assert np.all(np.diff(dx) > 0)
    for v in (0.01e-3, 0.1e-3, 1e-3, 2.5e-3):
        a, b = (physical_realization(**{**base, "localization_m": x, "repeatability_m": 0.0,
                                        "trail_m": np.zeros((1, 2))}).dx_m[0] for x in (v, 2 * v))
        assert b > a and (v < 0.1e-3 or b > 1.5 * a), (v, a, b)

"""The fit's lateral free region: probed in the task's collision geometry, and what the hold force makes of it."""

from __future__ import annotations

import numpy as np
import pytest

from agile_core.deviation import Fit, LateralRegion, hold_force_n, physical_realization
from agile_core.free_region import probe_lateral_region

MM = 1e-3


def _task(name):
    from agile_core.cell import Cell

    return Cell().registry.task(name)


def _probe(name):
    t = _task(name)
    return probe_lateral_region(t.geoms(), np.asarray(t.T_part_assembled), t.clearance_m, t.success_tolerance_m)


def _support(region, row, angle_deg):
    k = int(np.argmin(np.abs(np.degrees(np.arctan2(region.normals[:, 1], region.normals[:, 0])) - angle_deg)))
    return region.support_m[row, k]


def test_the_connector_socket_is_a_slot_free_toward_its_release_side_and_the_lip_blocks_a_raised_plug():
    """From the geometry of tasks/connector_insertion/task.yaml: 0.1 mm per side, 1.6 mm release play on -x, the
    hook's top 0.5 mm under the lip; a plug held 0.75 mm short has its hook at the lip, 1 mm hook - 0.1 mm."""
    region = _probe("connector_insertion")
    seated = 0
    assert _support(region, seated, 0) == pytest.approx(0.1 * MM, abs=0.01 * MM)  # toward the latch
    assert _support(region, seated, 180) == pytest.approx(1.7 * MM, abs=0.01 * MM)  # release play + clearance
    assert _support(region, seated, 90) == pytest.approx(0.1 * MM, abs=0.01 * MM)
    assert _support(region, seated, -90) == pytest.approx(0.1 * MM, abs=0.01 * MM)
    raised = int(np.searchsorted(region.heights_m, 0.75 * MM))
    assert region.heights_m[raised] == pytest.approx(0.75 * MM)
    assert _support(region, raised, 0) == pytest.approx(-0.9 * MM, abs=0.01 * MM)  # must stay back of the lip
    assert region.round_radius_m() is None


@pytest.mark.parametrize("name", ["peg_in_hole", "screwing"])
def test_a_bore_is_round_at_every_height(name):
    """The 12-box ring of the built-in bores: the disk of half the clearance (0.2 mm diametral)."""
    radius = _probe(name).round_radius_m()
    assert radius == pytest.approx(0.1 * MM, rel=0.02)


def test_distance_to_a_region_from_rays_is_the_distance_to_the_rectangle():
    """A rectangle x in [-1.7, 0.1], y in [-0.1, 0.1] mm, given by its rays: the distance of any point to it."""
    phi = np.arange(32) * 2 * np.pi / 32
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    lo, hi = np.array([-1.7, -0.1]) * MM, np.array([0.1, 0.1]) * MM
    with np.errstate(divide="ignore"):
        t = np.min(np.where(u > 0, hi / u, np.where(u < 0, lo / u, np.inf)), axis=1)  # where each ray leaves it
    region = LateralRegion.from_rays([0.0], u, np.zeros((1, 32)), t[None])
    rng = np.random.default_rng(0)
    p = rng.normal(0.0, 0.5 * MM, (500, 2))
    exact = np.linalg.norm(np.maximum(0.0, np.maximum(lo - p, p - hi)), axis=1)
    got = region.interference_m(p, np.zeros(500))
    err = np.abs(got - exact)
    # 32 rays cut the corners of a slot 9 times longer than wide (its far corners lie 3.4° off the -x ray).
    assert np.median(err) < 1e-9 and err.max() < 0.07 * MM and np.mean(err > 0.01 * MM) < 0.02


def _fit_with(region):
    return Fit(depth_m=np.array([0.0, 5.0, 10.0]) * MM, engaged_m=10 * MM, radial_clearance_m=0.1 * MM,
               success_tolerance_m=2 * MM, region=region, lateral_axes_world=np.eye(3)[:2])


def test_hold_force_follows_the_measured_region_not_a_disk():
    """A seated plug pushed toward its release side meets nothing; toward the latch or a side wall, Hooke's law on
    what is past the wall; held 1 mm short of its seat (its joints' axial friction) the lip holds it back."""
    region = _probe("connector_insertion")
    k = 2000.0
    kw = dict(k_n_per_m=k, repeatability_m=0.0, localization_m=0.3 * MM, radial_clearance_m=0.1 * MM,
              trail_m=np.zeros(3), k_ref_n_per_m=k)
    seated = physical_realization(**kw, fit=_fit_with(region))
    e = np.array([[-0.5, 0.0], [0.4, 0.0], [0.0, -0.4]]) * MM
    got = hold_force_n(seated, e, np.zeros(3))
    np.testing.assert_allclose(got, [0.0, k * 0.3 * MM, k * 0.3 * MM], atol=k * 0.01 * MM)
    round_fit = physical_realization(**kw, fit=_fit_with(None))
    assert hold_force_n(round_fit, e[:1], np.zeros(1))[0] == pytest.approx(k * 0.4 * MM)  # a disk: all round
    # 1 mm of axial friction dead band: the tip stops 1 mm short; at the lip's height the latch travel is blocked.
    short = physical_realization(**kw, fit=_fit_with(region), axial_friction_n=np.full(3, k * 1.0 * MM))
    assert hold_force_n(short, np.array([[-1.2 * MM, 0.0]]), np.zeros(1))[0] == pytest.approx(0.0, abs=1e-9)  # free
    assert hold_force_n(short, np.zeros((1, 2)), np.zeros(1))[0] == pytest.approx(k * 0.9 * MM, rel=0.02)

"""Ledges on the way in: probed in the task's collision geometry with the cell's lead-in, and what they cost."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.special import ndtr

from agile_core.deviation import Fit, Ledges, hold_force_n, physical_realization
from agile_core.free_region import ledges, probe_ledges
from agile_core.lead_in import LEAD_IN_CHAMFER_M
from aif_paths import peg_path, spec

MM = 1e-3
ROOT = Path(__file__).resolve().parents[1]


def _task(name):
    from agile_core.cell import Cell

    return Cell().registry.task(name)


def _ledges(name, **kw):
    t = _task(name)
    nom = t.nominal_path()
    return t, nom, ledges(t.geoms(), nom.positions_m, nom.quats_wxyz, t.clearance_m, 0.3, **kw)


def test_the_connector_hook_catches_on_the_lip_top_when_the_plug_goes_in_offset_toward_the_latch():
    """tasks/connector_insertion/task.yaml: the hook (1 mm out of the plug's +x face, its bottom 5.5 mm above the
    tip) passes the lip's inner face (0.1 mm clearance past the plug) with the margin the path leaves on -x."""
    t, nom, L = _ledges("connector_insertion")
    lip = (L.depth_m > 5.0 * MM) & (L.normals[:, 0] > 0.95)
    assert lip.any()
    x_path = nom.positions_m[L.path_index[lip][0], 0]  # the way in runs on the release side, then latches along +x
    margin = (5.0 + 0.1) * MM - (6.0 * MM + x_path)  # lip inner face - hook outer face
    assert L.support_m[lip].min() == pytest.approx(margin, abs=0.04 * MM)  # smaller overlaps slide off
    assert np.all(L.depth_m[lip] >= 5.5 * MM) and np.all(L.depth_m[lip] <= 6.0 * MM)
    deep = L.depth_m > 1.0 * MM
    assert not np.any(deep & (L.normals[:, 0] < 0)), "the release side has no ledge"


@pytest.mark.parametrize("name", ["peg_in_hole", "screwing"])
def test_a_chamfered_tip_is_guided_into_a_bore_and_catches_only_beyond_its_lead_in(name):
    """The 1 mm 45° lead-in (the physics check's) guides errors up to clearance + chamfer into the bore; beyond
    it the tip lands on the part's top face. Without the lead-in the rim catches anything past the clearance."""
    t, nom, L = _ledges(name)
    assert len(L.support_m) > 0
    assert L.support_m.min() >= 0.5 * t.clearance_m + 0.9 * LEAD_IN_CHAMFER_M
    bare = probe_ledges(t.geoms(), nom.positions_m, nom.quats_wxyz, t.clearance_m, 0.3)
    assert bare.support_m.min() == pytest.approx(0.5 * t.clearance_m, abs=0.05 * MM)


def test_caught_share_is_the_normal_tail_beyond_a_ledge_from_its_path_point_on():
    L = Ledges(np.array([2]), np.array([[1.0, 0.0]]), np.array([0.5 * MM]), np.array([5.0 * MM]))
    lag = np.zeros((5, 2))
    lag[:, 0] = 0.3 * MM
    share = L.caught_share(lag, 0.3 * MM)
    assert np.all(share[:2] == 0)
    assert share[2:] == pytest.approx(np.full(3, ndtr(-(0.5 - 0.3) / 0.3)), abs=0.01)
    # offsets across the ledge, along it, and away from it
    first = L.first_caught(lag, np.array([[0.25, 0.0], [0.1, 3.0], [-1.0, 0.0]]) * MM)
    assert first.tolist() == [2, 5, 5]


def _fit_with(ledges_):
    depth = np.array([-2.0, 2.0, 6.0, 10.0]) * MM
    return Fit(depth_m=depth, engaged_m=10 * MM, radial_clearance_m=0.1 * MM, success_tolerance_m=2 * MM,
               axis_world=np.array([0.0, 0.0, -1.0]), seat_gap_m=np.inf, ledges=ledges_,
               lateral_axes_world=np.eye(3)[:2])


def test_a_caught_share_is_no_assembly_in_the_realization_and_the_outcome_draws():
    L = Ledges(np.array([2]), np.array([[1.0, 0.0]]), np.array([0.45 * MM]), np.array([6.0 * MM]))
    lag = np.tile([0.38 * MM, 0.0], (4, 1))
    kw = dict(k_n_per_m=1500.0, repeatability_m=0.0, localization_m=0.3 * MM, radial_clearance_m=0.1 * MM,
              trail_m=np.zeros(4), k_ref_n_per_m=1500.0)
    plain = physical_realization(**kw, fit=_fit_with(None))
    r = physical_realization(**kw, fit=_fit_with(L), moving_lag_m=lag)
    expected = ndtr(-(0.45 - 0.38) / 0.3)
    assert r.fail_share[-1] == pytest.approx(expected, abs=0.01)
    assert r.sources["predicted_success"] == pytest.approx(plain.sources["predicted_success"] * (1 - r.fail_share[-1]))
    # without ledges nothing is caught on the way in; by the end the share not assembled is the stall's
    assert np.all(plain.fail_share[:-1] == 0.0)
    assert plain.fail_share[-1] == pytest.approx(1.0 - plain.sources["predicted_success"], abs=1e-12)
    e = np.random.default_rng(0).normal(0.0, 0.3 * MM, (20000, 2))
    F = hold_force_n(r, e, np.zeros(len(e)), approach_error_m=e)
    assert np.mean(~np.isfinite(F)) == pytest.approx(expected, abs=0.01)
    assert np.all(np.isfinite(hold_force_n(plain, e, np.zeros(len(e)), approach_error_m=e)))


def test_the_caught_share_costs_the_preference_per_step_and_plane_and_the_goal_once():
    """λ (16 nats) per step and plane for the share observed off the preferred cell with certainty, and the
    end outcome's KL from the goal preference (the paper's r_g = 1000 read as ln C), checked with scipy's KL."""
    from scipy.special import expit
    from scipy.stats import entropy

    from agile_aif.evaluator import AifEvaluator
    from agile_core.interfaces import Candidate

    nominal = peg_path()
    n = len(nominal.positions_m)
    ev = AifEvaluator()
    assert ev.goal_preference_nats == 1000.0
    base = ev.evaluate(nominal, [Candidate(spec("r"), None, np.full(n, 0.1 * MM))])[0]
    share = 0.25
    caught = ev.evaluate(nominal, [Candidate(spec("r"), None, np.full(n, 0.1 * MM), fail_share=np.full(n, share))])[0]
    steps = base.breakdown["n_substeps"]
    # ln C(not assembled) = -1000 - ln(1 + e^-1000): the KL is 1000 F - H(F) to double precision
    assert caught.score - base.score == pytest.approx(16.0 * 2 * share * steps + 1000.0 * share
                                                      - entropy([share, 1 - share]), rel=1e-9)
    c = expit(-20.0)  # a goal preference whose c does not underflow: scipy's KL itself
    weak = AifEvaluator(goal_preference_nats=20.0)
    weak_caught = weak.evaluate(nominal, [Candidate(spec("r"), None, np.full(n, 0.1 * MM), fail_share=np.full(n, share))])[0]
    assert weak_caught.score - base.score == pytest.approx(16.0 * 2 * share * steps
                                                           + entropy([share, 1 - share], [c, 1 - c]), rel=1e-9)
    unscored = AifEvaluator(goal_preference_nats=None)
    assert (unscored.evaluate(nominal, [Candidate(spec("r"), None, np.full(n, 0.1 * MM), fail_share=np.full(n, share))])[0].score
            - base.score) == pytest.approx(16.0 * 2 * share * steps, rel=1e-9)


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), "1000"])
def test_a_bad_goal_preference_is_refused_with_the_value(bad):
    from agile_aif.evaluator import AifEvaluator
    from agile_core.errors import ConfigError

    with pytest.raises(ConfigError, match="goal_preference_nats"):
        AifEvaluator(goal_preference_nats=bad)


def test_a_share_not_assembled_at_the_end_raises_g_strictly():
    """More parts not assembled by the end, the higher G, at every share (the end outcome's KL is increasing)."""
    from agile_aif.evaluator import AifEvaluator
    from agile_core.interfaces import Candidate

    nominal = peg_path()
    n = len(nominal.positions_m)
    shares = [0.0, 1e-6, 0.01, 0.2, 0.5, 0.9, 1.0]
    cands = []
    for i, f in enumerate(shares):
        fail = np.zeros(n)
        fail[-1] = f
        cands.append(Candidate(spec(f"r{i}"), None, np.full(n, 0.1 * MM), fail_share=fail))
    G = [s.score for s in AifEvaluator().evaluate(nominal, cands)]
    assert np.all(np.diff(G) > 0)


def test_a_bad_fail_share_is_refused_with_its_shape_and_range():
    from agile_aif.evaluator import AifEvaluator
    from agile_core.errors import AgileError
    from agile_core.interfaces import Candidate

    nominal = peg_path()
    n = len(nominal.positions_m)
    with pytest.raises(AgileError, match="fail_share"):
        AifEvaluator().evaluate(nominal, [Candidate(spec("r"), None, np.full(n, 1e-4), fail_share=np.full(n, 1.5))])


def test_arms_whose_moving_friction_drags_the_plug_toward_the_latch_are_predicted_to_catch():
    """The physics check: `sawyer` and the flipped-elbow `panda_yaw150` hang on the lip in 7 and 6 of 40 runs
    (docs/physics.md §6), the paper robots in none; their joints drag the tip 0.32-0.46 mm toward +x."""
    from agile_core.cell import Cell

    cell = Cell(["panda", "ur5e", "iiwa", "sawyer", "panda_yaw150"], [ROOT / "docs" / "physics_variants"])
    run = cell.run("connector_insertion")
    share = {c.name: float(c.fail_share[-1]) for c in run.candidates}
    assert share["sawyer"] > 0.15 and share["panda_yaw150"] > 0.15
    assert max(share["panda"], share["ur5e"], share["iiwa"]) < 0.05
    reasons = {r.name: " ".join(r.reasons) for r in run.report.robots}
    assert "catch on a ledge" in reasons["sawyer"] and "jam" not in reasons["sawyer"]


def _box(name, body, half_mm, pos_mm):
    return {"name": name, "body": body, "type": "box", "size_m": [v * MM for v in half_mm],
            "pos_m": [v * MM for v in pos_mm], "quat_wxyz": [1.0, 0.0, 0.0, 0.0]}


@pytest.mark.parametrize("margin_mm, tab_height_mm", [(0.3, 4.0), (0.8, 7.0)])
def test_a_tab_over_a_ledge_is_found_at_the_geometry_s_margin_and_depth(margin_mm, tab_height_mm):
    """Any geometry, not the shipped connector: a plug with a tab on +x going straight down past a ledge whose
    inner face is ``margin`` beyond the tab; nothing else to touch. The ledge faces the motion along +x only."""
    tab_out = 5.0  # the tab's outer face, mm from the plug's axis
    geoms = [_box("plug", "object", [3, 3, 8], [0, 0, 8]),
             _box("tab", "object", [1, 1.5, 1], [tab_out - 1, 0, tab_height_mm + 1]),
             _box("ledge", "part", [2, 4, 1], [tab_out + margin_mm + 2, 0, -1])]
    z = np.linspace(10.0, -10.0, 21) * MM
    path = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    L = ledges(geoms, path, np.tile([1.0, 0, 0, 0], (len(z), 1)), 0.2 * MM, 0.3)  # with the lead-in
    assert not np.any(L.normals[:, 0] < -0.5)
    tab = (L.normals[:, 0] > 0.99) & (L.depth_m > 1.0 * MM)
    assert L.support_m[tab].min() == pytest.approx(margin_mm * MM, abs=0.04 * MM)
    assert tab_height_mm * MM <= L.depth_m[tab].min() <= (tab_height_mm + 0.5) * MM
    # ... and the plug's own chamfered tip lands on the ledge's top beyond its lead-in when offset that far
    mouth = (L.normals[:, 0] > 0.99) & (L.depth_m <= 1.0 * MM)
    plug_gap = tab_out + margin_mm - 3.0
    assert L.support_m[mouth].min() == pytest.approx((plug_gap + LEAD_IN_CHAMFER_M / MM) * MM, abs=0.05 * MM)

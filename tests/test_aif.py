"""The aif evaluator end to end on synthetic paths (and on the shipped tasks when they are there)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import agile_aif
from aif_paths import candidate, paper_candidates, path_from, peg_path, realized_path, spec
from agile_aif.discretize import principal_axes
from agile_aif.evaluator import AifEvaluator
from agile_core.errors import AgileError, ConfigError
from agile_core.interfaces import Candidate, EvaluationContext
from agile_core.plugins import PluginHost
from agile_core.registry import Registry

MODES = [(m, n) for m in ("paper", "exact") for n in ("constant", "accumulating")]


def registry() -> Registry:
    host = PluginHost(entry_points=False)
    host.add(agile_aif, "aif")
    return Registry.build(host)


def scores_of(ev, nominal, cands):
    return np.array([s.score for s in ev.evaluate(nominal, cands)])


def test_registered_through_the_hook():
    ev = registry().evaluator("aif", mode="exact", noise="accumulating", obs_cells=7)
    assert ev.name == "aif" and ev.mode == "exact" and ev.noise == "accumulating" and ev.obs_cells == 7


@pytest.mark.parametrize("mode,noise", MODES)
@pytest.mark.parametrize("step_mm", [0.3, 1.0, 3.0])
def test_paper_ranking_panda_ur5e_iiwa(mode, noise, step_mm):
    nominal = peg_path(step_mm)
    cands = paper_candidates(len(nominal))
    scores = AifEvaluator(mode=mode, noise=noise).evaluate(nominal, cands)
    G = np.array([s.score for s in scores])
    assert np.isfinite(G).all()
    assert G[0] < G[1] < G[2], G  # Panda < UR5e < iiwa (paper Fig. 8)
    p = np.array([s.probability for s in scores])
    np.testing.assert_allclose(p.sum(), 1.0)
    assert p[0] > p[1] > p[2] > 0  # follows the score order, and no robot is certain to lose


def test_probability_is_counted_on_the_outcome_samples_of_the_context():
    """P(best) = share of the context's draws in which a robot's outcome is lowest, kept in score order."""
    nominal = peg_path(1.0)
    n = len(nominal)
    cands = [candidate("a", 0.1e-3, n), candidate("b", 0.2e-3, n), candidate("c", 0.3e-3, n)]
    rng = np.random.default_rng(1)
    shared = rng.normal(size=5000)
    # in newtons, spread far wider than the 1 mN within which two outcomes count as a tie
    samples = {"a": 1e3 * (1.0 + 0.5 * shared + rng.normal(size=5000)),
               "b": 1e3 * (1.2 + 0.5 * shared + rng.normal(size=5000)), "c": 1e3 * (5.0 + rng.normal(size=5000))}
    X = np.stack([samples[k] for k in "abc"])
    expected = np.bincount(X.argmin(axis=0), minlength=3) / 5000
    ctx = EvaluationContext(task="t", clearance_m=2e-4, outcome_samples=samples)
    p = np.array([s.probability for s in AifEvaluator().evaluate(nominal, cands, ctx)])
    np.testing.assert_allclose(p, expected, atol=1e-12)  # already in score order: no pooling needed
    # Samples that contradict the score order are pooled (isotonic): a and b swap their draws.
    ctx2 = EvaluationContext(task="t", clearance_m=2e-4, outcome_samples={"a": samples["b"], "b": samples["a"],
                                                                          "c": samples["c"]})
    p2 = np.array([s.probability for s in AifEvaluator().evaluate(nominal, cands, ctx2)])
    np.testing.assert_allclose(p2[:2], expected[:2].mean(), atol=1e-12)
    np.testing.assert_allclose(p2.sum(), 1.0)


def test_identical_robots_get_identical_G_and_probability():
    nominal = peg_path(1.0)
    n = len(nominal)
    cands = [candidate("a", 1e-4, n), candidate("b", 1e-4, n), candidate("c", 2e-4, n), candidate("d", 1e-4, n)]
    scores = AifEvaluator().evaluate(nominal, cands)
    G = np.array([s.score for s in scores])
    p = np.array([s.probability for s in scores])
    assert G[0] == G[1] == G[3] and G[2] > G[0]
    assert p[0] == p[1] == p[3] > p[2]
    # ... and the batch does not change a robot's value while the largest Δx (the grid) is the same
    np.testing.assert_allclose(scores_of(AifEvaluator(), nominal, cands[1:3]), G[1:3], rtol=1e-13)


@pytest.mark.parametrize("mode,noise", MODES)
def test_larger_displacement_error_gives_larger_G(mode, noise):
    nominal = peg_path(1.0)
    n = len(nominal)
    dx = [0.0, 0.02e-3, 0.05e-3, 0.075e-3, 0.1e-3, 0.15e-3, 0.1875e-3, 0.3e-3, 0.6e-3]
    G = scores_of(AifEvaluator(mode=mode, noise=noise), nominal, [candidate(f"r{i}", d, n) for i, d in enumerate(dx)])
    assert np.all(np.diff(G) > 0), G


@pytest.mark.parametrize("mode,noise", MODES)
def test_translation_invariance(mode, noise):
    nominal = peg_path(1.0)
    n = len(nominal)
    rng = np.random.default_rng(3)
    offset = rng.normal(0, 0.05e-3, (n, 3))  # realized positions off the nominal by tens of µm
    cands = [
        Candidate(spec("a"), realized_path("a", nominal.positions_m + offset), np.full(n, 0.08e-3)),
        Candidate(spec("b"), None, np.full(n, 0.15e-3)),
    ]
    shift = np.array([0.31, -0.27, 0.05])
    moved = path_from(nominal.positions_m + shift)
    cands_moved = [
        Candidate(spec("a"), realized_path("a", nominal.positions_m + offset + shift), np.full(n, 0.08e-3)),
        Candidate(spec("b"), None, np.full(n, 0.15e-3)),
    ]
    ev = AifEvaluator(mode=mode, noise=noise)
    np.testing.assert_allclose(scores_of(ev, moved, cands_moved), scores_of(ev, nominal, cands), rtol=1e-9)


def test_realized_offset_increases_G():
    nominal = peg_path(1.0)
    n = len(nominal)
    axes = principal_axes(nominal.positions_m).axes
    off = 0.3e-3 * axes[2]  # 0.3 mm sideways, in both planes (PC3 is in both)
    cands = [
        Candidate(spec("on"), realized_path("on", nominal.positions_m), np.full(n, 0.1e-3)),
        Candidate(spec("off"), realized_path("off", nominal.positions_m + off), np.full(n, 0.1e-3)),
    ]
    G = scores_of(AifEvaluator(), nominal, cands)
    assert G[1] > G[0]
    # a robot at the nominal is the same as one without a realized path
    np.testing.assert_allclose(G[0], scores_of(AifEvaluator(), nominal, [candidate("x", 0.1e-3, n)])[0], rtol=1e-12)


def test_realized_start_outside_every_window_is_infeasible_not_clamped():
    nominal = peg_path(1.0)
    n = len(nominal)
    axes = principal_axes(nominal.positions_m).axes
    scores = AifEvaluator().evaluate(
        nominal,
        [
            Candidate(spec(f"o{k}"), realized_path(f"o{k}", nominal.positions_m + off * axes[2]), np.full(n, 0.1e-3))
            for k, off in enumerate([0.0, 0.15e-3, 0.3e-3, 5e-3, 50e-3])
        ],
    )
    G = [s.score for s in scores]
    assert np.isfinite(G[:3]).all() and G[0] < G[1] < G[2]  # resolved, not saturated
    for s in scores[3:]:
        assert not s.feasible and s.score is None and "outside the" in s.reasons[-1] and "window" in s.reasons[-1]


def test_g_grows_with_a_large_deviation_instead_of_saturating():
    """Windows widen with the largest Δx: 1, 5 and 50 mm are resolved, not clamped to one value."""
    nominal = peg_path(1.0)
    n = len(nominal)
    G = scores_of(AifEvaluator(), nominal, [candidate(f"r{i}", d, n) for i, d in enumerate([1e-3, 2e-3, 5e-3])])
    assert G[0] < G[1] < G[2] and (G[2] - G[1]) / G[1] > 0.1, G


@pytest.mark.parametrize("dx_mm", [0.01, 0.03, 0.1, 0.3, 1.0, 2.5])
def test_a_2x_deviation_is_visible_at_any_size(dx_mm):
    nominal = peg_path(1.0)
    n = len(nominal)
    ctx = EvaluationContext(task="t", clearance_m=2e-4)
    G = [s.score for s in AifEvaluator().evaluate(nominal, [candidate("a", dx_mm * 1e-3, n),
                                                             candidate("b", 2 * dx_mm * 1e-3, n)], ctx)]
    assert (G[1] - G[0]) / G[0] > 0.1, G


def test_g_strictly_increasing_over_0_01_to_5_mm_in_one_comparison():
    nominal = peg_path(1.0)
    n = len(nominal)
    dx = np.geomspace(0.01e-3, 5e-3, 25)
    ctx = EvaluationContext(task="t", clearance_m=2e-4)
    G = np.array([s.score for s in AifEvaluator().evaluate(nominal, [candidate(f"r{i}", d, n)
                                                                      for i, d in enumerate(dx)], ctx)])
    assert np.all(np.diff(G) > 0), G


def test_configuration_model_dx_along_the_path():
    nominal = peg_path(1.0)
    n = len(nominal)
    ramp = np.linspace(0.075e-3, 0.1875e-3, n)
    G = scores_of(
        AifEvaluator(), nominal, [candidate("lo", 0.075e-3, n), candidate("ramp", ramp, n), candidate("hi", 0.1875e-3, n)]
    )
    assert G[0] < G[1] < G[2]


def test_infeasible_robots_keep_reasons_and_get_no_probability():
    nominal = peg_path(1.0)
    n = len(nominal)
    cands = paper_candidates(n)
    cands[0] = Candidate(cands[0].spec, None, cands[0].dx_m, feasible=False, reasons=["point 3 out of reach"])
    scores = AifEvaluator().evaluate(nominal, cands)
    assert scores[0].feasible is False and scores[0].score is None and scores[0].probability is None
    assert scores[0].reasons == ["point 3 out of reach"]
    assert scores[1].probability > scores[2].probability
    np.testing.assert_allclose(scores[1].probability + scores[2].probability, 1.0)
    none = AifEvaluator().evaluate(nominal, [Candidate(c.spec, None, c.dx_m, feasible=False) for c in cands])
    assert all(s.score is None for s in none)


def test_breakdown_is_small_json_and_adds_up():
    nominal = peg_path(1.0)
    scores = AifEvaluator().evaluate(nominal, paper_candidates(len(nominal)))
    for s in scores:
        text = json.dumps(s.model_dump())
        assert len(text) < 20000
        b = s.breakdown
        np.testing.assert_allclose(sum(p["G"] for p in b["planes"]), s.score, rtol=1e-12)
        np.testing.assert_allclose(b["risk"] + b["ambiguity"], s.score, rtol=1e-12)
        np.testing.assert_allclose(sum(b["window_G"]), s.score, rtol=1e-6)
        assert 0 <= b["worst_step"]["step"] < len(nominal) - 1
        assert b["n_steps"] == len(nominal) - 1 and b["n_substeps"] >= b["n_steps"]


def test_details_arrays():
    nominal = peg_path(1.0)
    cands = paper_candidates(len(nominal))
    ev = AifEvaluator()
    d = ev.details(nominal, cands)
    scores = ev.evaluate(nominal, cands)
    R, P, W, L = d.G.shape
    N = d.state_cells
    assert (R, P) == (3, 2) and d.mask.shape == (W, L) and d.belief.shape == (R, P, W, L + 1, N, N)
    np.testing.assert_allclose(d.G_total, [s.score for s in scores], rtol=1e-12)
    np.testing.assert_allclose(d.G.sum(axis=(1, 2, 3)), d.G_total, rtol=1e-12)
    np.testing.assert_allclose(d.G_step.sum(axis=(1, 2)), d.G_total, rtol=1e-12)
    np.testing.assert_allclose(d.G_window.sum(axis=1), d.G_total, rtol=1e-12)
    np.testing.assert_allclose(d.risk + d.ambiguity, d.G)
    assert (d.G[:, :, ~d.mask] == 0).all() and (d.policy_step[~d.mask] == -1).all()
    np.testing.assert_allclose(d.belief.sum(axis=(-1, -2)), 1.0, rtol=1e-12)
    np.testing.assert_allclose(d.probability, [s.probability for s in scores])
    # the geometry maps cells back to the world: each window's first nominal point lies in its grid
    for p in range(2):
        for w in (0, W // 2, W - 1):
            centres = d.cell_centres_world(p, w)  # (N, N, 3)
            pt = d.nominal_sub_world_m[d.point_index[w, 0]]
            u, v = d.plane_axes_world[p]
            rel = pt - d.window_origin_world_m[p, w]
            iu, iv = int(rel @ u // d.cell_size_m), int(rel @ v // d.cell_size_m)
            for x in (rel @ u, rel @ v):  # at least half a cell of margin
                assert 0.5 * d.cell_size_m - 1e-12 <= x <= (N - 0.5) * d.cell_size_m + 1e-12
            np.testing.assert_allclose((centres[iv, iu] - pt) @ u, (iu + 0.5) * d.cell_size_m - rel @ u, atol=1e-12)
    # a robot's belief concentrates on the nominal cell: the best robot most
    peak = d.belief.reshape(R, P, W, L + 1, -1).max(axis=-1)[:, :, :, 0].mean(axis=(1, 2))
    assert peak[0] > peak[1] > peak[2]


def test_step_beliefs_are_the_last_sub_step_of_each_policy_step():
    nominal = peg_path(3.0)  # 3 mm steps: several sub-steps each
    d = AifEvaluator().details(nominal, paper_candidates(len(nominal)))
    sb = d.step_beliefs()
    assert sb.shape == (3, 2, len(nominal) - 1, d.state_cells, d.state_cells)
    np.testing.assert_allclose(sb.sum(axis=(-1, -2)), 1.0, rtol=1e-12)
    k = 4
    w, l = [int(x[-1]) for x in np.nonzero(d.policy_step == k)]  # last sub-step of step k
    np.testing.assert_allclose(sb[:, :, k], d.belief[:, :, w, l + 1])


def test_details_without_beliefs_and_without_feasible_robots():
    nominal = peg_path(2.0)
    cands = paper_candidates(len(nominal))
    d = AifEvaluator().details(nominal, cands, beliefs=False)
    assert d.belief is None and d.G.shape[0] == 3
    d0 = AifEvaluator().details(nominal, [Candidate(c.spec, None, c.dx_m, feasible=False) for c in cands])
    assert d0.G.shape[0] == 0 and d0.G_total.shape == (0,)


# -- bad input ----------------------------------------------------------------------------
def test_fewer_than_two_points_is_an_error():
    with pytest.raises(AgileError, match="at least 2"):
        AifEvaluator().evaluate(path_from([[0, 0, 0.1]]), [candidate("a", 1e-4, 1)])


def test_nan_in_path_is_an_error():
    pos = peg_path(1.0).positions_m.copy()
    pos[5, 1] = np.nan
    with pytest.raises(AgileError, match=r"non-finite positions at point\(s\) \[5\]"):
        AifEvaluator().evaluate(path_from(pos), [candidate("a", 1e-4, len(pos))])


def test_bad_dx_is_an_error():
    nominal = peg_path(1.0)
    n = len(nominal)
    for dx in (-1e-4, np.nan):
        with pytest.raises(AgileError, match="robot 'a'.*displacement error"):
            AifEvaluator().evaluate(nominal, [candidate("a", dx, n)])
    with pytest.raises(AgileError, match=r"shape \(3,\)"):
        AifEvaluator().evaluate(nominal, [Candidate(spec("a"), None, np.ones(3) * 1e-4)])


def test_zero_dx_is_finite_and_best():
    nominal = peg_path(1.0)
    n = len(nominal)
    for mode, noise in MODES:
        G = scores_of(AifEvaluator(mode=mode, noise=noise), nominal, [candidate("z", 0.0, n), candidate("p", 0.075e-3, n)])
        assert np.isfinite(G).all() and 0 <= G[0] < G[1]


def test_stationary_path_is_defined():
    pos = np.tile([0.1, 0.2, 0.3], (12, 1))
    cands = [candidate("a", 0.075e-3, 12), candidate("b", 0.1875e-3, 12)]
    for mode, noise in MODES:
        G = scores_of(AifEvaluator(mode=mode, noise=noise), path_from(pos), cands)
        assert np.isfinite(G).all() and G[0] < G[1]
    ax = principal_axes(pos)
    np.testing.assert_allclose(ax.axes, np.eye(3), atol=1e-12)  # tied PCA -> world axes


def test_collinear_path_is_defined_and_deterministic():
    z = np.linspace(0.05, 0.0, 30)
    pos = np.stack([np.zeros(30), np.zeros(30), z], axis=1)
    ax = principal_axes(pos)
    np.testing.assert_allclose(np.abs(ax.axes[0]), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(ax.axes[1:], [[1, 0, 0], [0, 1, 0]], atol=1e-12)  # tied -> x, y
    cands = [candidate("a", 0.075e-3, 30), candidate("b", 0.1875e-3, 30)]
    G1 = scores_of(AifEvaluator(), path_from(pos), cands)
    G2 = scores_of(AifEvaluator(), path_from(pos), cands)
    assert np.isfinite(G1).all() and G1[0] < G1[1] and (G1 == G2).all()


def test_bad_options_are_config_errors():
    from agile_core.registry import Registry

    with pytest.raises(ConfigError, match="unknown option.*colour for evaluator 'aif'; valid: cell_size_m"):
        Registry.build().evaluator("aif", colour="red")
    with pytest.raises(ConfigError, match="unknown mode 'fast'; choose one of paper, exact"):
        AifEvaluator(mode="fast")
    with pytest.raises(ConfigError, match="noise"):
        AifEvaluator(noise="none")
    with pytest.raises(ConfigError, match="obs_cells"):
        AifEvaluator(obs_cells=12)
    with pytest.raises(ConfigError, match="cell_size_m"):
        AifEvaluator(cell_size_m=0)
    with pytest.raises(ConfigError, match="preference_cost_nats"):
        AifEvaluator(preference_cost_nats=-1.0)


@pytest.mark.parametrize("cells", [(10, 7), (10, 8), (12, 9), (6, 4)])
def test_grid_sizes(cells):
    nominal = peg_path(1.0)
    G = scores_of(AifEvaluator(state_cells=cells[0], obs_cells=cells[1]), nominal, paper_candidates(len(nominal)))
    assert np.isfinite(G).all() and G[0] < G[1] < G[2]


# -- the shipped tasks --------------------------------------------------------------------------
def _shipped_nominals():
    try:
        from agile_core.cell import default_T_world_part
        import agile_tasks
    except ImportError:
        return []
    host = PluginHost(entry_points=False)
    host.add(agile_tasks, "tasks")
    out = []
    for name, task in sorted(Registry.build(host).tasks.items()):
        try:
            out.append(pytest.param(task.nominal_path().transformed(default_T_world_part()), id=name))
        except AgileError:
            continue
    return out


SHIPPED = _shipped_nominals()


@pytest.mark.skipif(not SHIPPED, reason="no shipped task nominal paths yet")
@pytest.mark.parametrize("nominal", SHIPPED)
def test_shipped_tasks_rank_panda_ur5e_iiwa(nominal):
    cands = paper_candidates(len(nominal))
    for mode, noise in MODES:
        G = scores_of(AifEvaluator(mode=mode, noise=noise), nominal, cands)
        assert G[0] < G[1] < G[2], (mode, noise, G)
    n = len(nominal)
    reps = [0.05e-3, 0.1e-3, 0.15e-3, 0.2e-3]
    G = scores_of(AifEvaluator(), nominal, [candidate(f"r{i}", d, n) for i, d in enumerate(reps)])
    assert np.all(np.diff(G) > 0)


def test_nanometre_residuals_do_not_move_a_start_off_a_cell_edge():
    """Straight path whose points fall on cell edges (1.5 cells apart): an IK residual of 0.1 nm must not change G
    (it did, by 8 %, on the shipped peg path before the realized start was taken as nominal + whole-cell offset)."""
    z = 0.1 + np.arange(40) * -0.24e-3  # 0.16 mm cells on the 0.2 mm clearance: every other point on an edge
    pos = np.stack([np.zeros(40), np.zeros(40), z], axis=1)
    nominal = path_from(pos)
    ctx = EvaluationContext(task="t", clearance_m=2e-4)
    noisy = pos + np.random.default_rng(0).normal(0.0, 1e-10, pos.shape)
    G_nom = scores_of_ctx(nominal, [candidate("a", 0.1e-3, 40)], ctx)
    G_real = scores_of_ctx(nominal, [Candidate(spec("a"), realized_path("a", noisy), np.full(40, 0.1e-3))], ctx)
    np.testing.assert_allclose(G_real, G_nom, rtol=1e-12)


def scores_of_ctx(nominal, cands, ctx):
    return np.array([s.score for s in AifEvaluator().evaluate(nominal, cands, ctx)])

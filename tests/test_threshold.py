"""The threshold evaluator (paper §V): per-step limits on a scoring evaluator."""

from __future__ import annotations

import numpy as np
import pytest

import agile_aif
import agile_baseline
import agile_threshold
from aif_paths import candidate, paper_candidates, peg_path
from agile_aif.evaluator import AifEvaluator
from agile_baseline.evaluator import BaselineEvaluator
from agile_core.errors import AgileError, ConfigError
from agile_core.plugins import PluginHost
from agile_core.registry import Registry
from agile_core.interfaces import EvaluationContext
from agile_threshold.evaluator import ThresholdEvaluator

CTX = EvaluationContext(task="synthetic_peg", clearance_m=0.2e-3)


def test_given_threshold_rejects_and_names_step_window_plane():
    nominal = peg_path(1.0)
    cands = paper_candidates(len(nominal))
    aif = AifEvaluator()
    d = aif.details(nominal, cands, beliefs=False, context=CTX)
    worst = d.G.max(axis=(1, 2, 3))  # (3,) worst per-step G of each robot
    thr = 0.5 * (worst[1] + worst[2])  # between UR5e and iiwa
    scores = ThresholdEvaluator(threshold=thr, inner=aif).evaluate(nominal, cands, CTX)
    assert [s.feasible for s in scores] == [True, True, False]
    iiwa = scores[2]
    assert iiwa.score is None and iiwa.probability is None
    r = iiwa.reasons[-1]
    first = iiwa.breakdown["first_violation"]
    assert f"at step {first['step']} (window {first['window']}, plane {first['plane']}" in r
    assert first["value"] > thr and iiwa.breakdown["inner_score"] == pytest.approx(d.G_total[2])
    # the first violation is the first step (in time) whose G exceeds the threshold, in either plane
    over = d.G[2] > thr  # (2, W, L)
    w = first["window"]
    assert over[:, w].any() and not over[:, :w].any()
    # probabilities are renormalized over the robots that remain
    np.testing.assert_allclose(scores[0].probability + scores[1].probability, 1.0)
    assert scores[0].score == pytest.approx(d.G_total[0])


def test_threshold_above_everyone_changes_nothing():
    nominal = peg_path(1.0)
    cands = paper_candidates(len(nominal))
    plain = AifEvaluator().evaluate(nominal, cands, CTX)
    thr = ThresholdEvaluator(threshold=1e6, inner=AifEvaluator()).evaluate(nominal, cands, CTX)
    assert [s.score for s in thr] == [s.score for s in plain]
    assert all(s.breakdown["steps_over"] == 0 for s in thr)


def test_calibrated_from_a_displacement_limit():
    nominal = peg_path(1.0)
    cands = paper_candidates(len(nominal))  # Δx 0.075, 0.1, 0.1875 mm
    for limit_mm, feasible in ((0.15, [True, True, False]), (0.09, [True, False, False]), (0.2, [True] * 3)):
        ev = ThresholdEvaluator(dx_limit_m=limit_mm * 1e-3, inner=AifEvaluator())
        assert [s.feasible for s in ev.evaluate(nominal, cands, CTX)] == feasible, limit_mm
    thr = ThresholdEvaluator(dx_limit_m=0.15e-3, inner=AifEvaluator()).calibrated_threshold(nominal, CTX)
    ref = AifEvaluator().details(nominal, [candidate("ref", 0.15e-3, len(nominal))], beliefs=False, context=CTX)
    assert thr == pytest.approx(ref.G.max())


@pytest.mark.slow
@pytest.mark.parametrize("mode,noise", [("paper", "constant"), ("exact", "constant"), ("paper", "accumulating"),
                                        ("exact", "accumulating")])
def test_never_rejects_a_robot_whose_every_deviation_is_below_the_reference(mode, noise):
    """Sweep: robots with random per-point Δx below the limit pass, with one point above it they are rejected."""
    nominal = peg_path(1.0)
    n = len(nominal)
    rng = np.random.default_rng(7)
    for limit_mm in (0.01, 0.05, 0.2, 1.0, 5.0):
        limit = limit_mm * 1e-3
        below = [candidate(f"b{i}", limit * rng.uniform(0.05, 0.999, n), n) for i in range(6)]
        below.append(candidate("equal", limit, n))  # equal to the reference is not worse
        ev = ThresholdEvaluator(dx_limit_m=limit, inner=AifEvaluator(mode=mode, noise=noise))
        scores = ev.evaluate(nominal, below, CTX)
        assert all(s.feasible for s in scores), (limit_mm, [s.reasons for s in scores if not s.feasible])
        above = []
        for i in range(4):
            dx = limit * rng.uniform(0.05, 0.95, n)
            k = int(rng.integers(1, n - 8))
            dx[k : k + 8] = limit * rng.uniform(1.5, 3.0)  # worse than the reference on a stretch of the path
            above.append(candidate(f"a{i}", dx, n))
        scores = ev.evaluate(nominal, above, CTX)
        assert not any(s.feasible for s in scores), limit_mm
        for s, c in zip(scores, above):
            step = s.breakdown["first_violation"]["step"]
            assert c.dx_m[step] > limit or c.dx_m[step + 1] > limit  # rejected where its Δx is above the limit


def test_default_limit_is_the_task_clearance():
    """With no threshold given, the reference robot's Δx is the task's clearance from the context."""
    nominal = peg_path(1.0)
    cands = paper_candidates(len(nominal))
    ev = ThresholdEvaluator(inner=AifEvaluator())
    assert ev.dx_limit_for(CTX) == pytest.approx(0.2e-3)
    scores = ev.evaluate(nominal, cands, CTX)
    assert [s.feasible for s in scores] == [True, True, True]  # iiwa's 0.1875 mm < 0.2 mm
    assert "task clearance" in scores[0].breakdown["threshold_source"]
    wide = candidate("sloppy", 0.3e-3, len(nominal))
    assert ev.evaluate(nominal, [*cands, wide], CTX)[3].feasible is False


def test_wraps_the_baseline_in_mm():
    nominal = peg_path(1.0)
    scores = ThresholdEvaluator(threshold=0.12, inner=BaselineEvaluator()).evaluate(nominal, paper_candidates(len(nominal)), CTX)
    assert [s.feasible for s in scores] == [True, True, False]
    assert "displacement_mm 0.1875 exceeds the threshold 0.12 at step 0 (window 0, path; given)" in scores[2].reasons[-1]


def test_through_the_registry_with_inner_options():
    host = PluginHost(entry_points=False)
    for mod, name in ((agile_aif, "aif"), (agile_baseline, "baseline"), (agile_threshold, "threshold")):
        host.add(mod, name)
    reg = Registry.build(host)
    ctx = EvaluationContext(task="synthetic_peg", clearance_m=0.2e-3, make_evaluator=reg.evaluator)
    ev = reg.evaluator("threshold", threshold=50.0, inner="aif", mode="exact", obs_cells=7)
    inner = ev.inner_for(ctx)
    assert inner.mode == "exact" and inner.obs_cells == 7
    nominal = peg_path(1.0)
    assert len(ev.evaluate(nominal, paper_candidates(len(nominal)), ctx)) == 3
    # an option neither the threshold nor its inner evaluator knows names both and their options
    bad = reg.evaluator("threshold", foo=1)
    with pytest.raises(ConfigError, match=r"evaluator 'threshold' \(options: dx_limit_m, inner, threshold\).*"
                                          r"unknown option\(s\) foo for evaluator 'aif'; valid: cell_size_m"):
        bad.evaluate(nominal, paper_candidates(len(nominal)), ctx)


def test_bad_options():
    with pytest.raises(AgileError, match="task 'synthetic_peg' has no positive clearance"):
        nominal = peg_path(1.0)
        no_clearance = EvaluationContext(task="synthetic_peg", clearance_m=float("nan"))
        ThresholdEvaluator(inner=AifEvaluator()).evaluate(nominal, paper_candidates(len(nominal)), no_clearance)
    with pytest.raises(ConfigError, match="got both"):
        ThresholdEvaluator(threshold=1.0, dx_limit_m=1e-4, inner=AifEvaluator())
    with pytest.raises(ConfigError, match="positive"):
        ThresholdEvaluator(threshold=-1.0, inner=AifEvaluator())
    with pytest.raises(ConfigError, match="inner evaluator"):
        ThresholdEvaluator(threshold=1.0, inner=AifEvaluator(), mode="exact")
    with pytest.raises(ConfigError, match="cannot wrap itself"):
        ThresholdEvaluator(threshold=1.0, inner="threshold")
    with pytest.raises(ConfigError, match="no step_scores"):
        ThresholdEvaluator(threshold=1.0, inner=object())


def test_scores_and_steps_equal_the_separate_calls():
    nominal = peg_path(1.0)
    cands = paper_candidates(len(nominal))
    for ev in (AifEvaluator(), BaselineEvaluator()):
        scores, steps = ev.scores_and_steps(nominal, cands, CTX)
        assert [s.model_dump() for s in scores] == [s.model_dump() for s in ev.evaluate(nominal, cands, CTX)]
        for a, b in zip(steps.values, ev.step_scores(nominal, cands, CTX).values):
            np.testing.assert_array_equal(a, b)


def test_reference_robot_under_each_deviation_model():
    """The default limit is a robot of the cell's mean stiffness whose repeatability is the clearance, realized by
    the Δx model in use; the physical one checked against the Rayleigh closed form (scipy), not our quadrature."""
    from scipy.stats import norm

    from agile_core.deviation import RP_PER_SIGMA, reference_dx_m

    c, loc = 0.2e-3, 0.3e-3
    assert reference_dx_m("paper", c, loc) == reference_dx_m("static", c) == pytest.approx(c)
    assert reference_dx_m("configuration", c, loc) == pytest.approx(c + loc)
    for loc_m in (0.0, 0.1e-3, 0.3e-3, 1e-3):
        sigma = np.hypot(loc_m, c / RP_PER_SIGMA)
        rayleigh = sigma * np.sqrt(2 * np.pi) * norm.cdf(-(c / 2) / sigma)  # E[max(0, R - c/2)], R ~ Rayleigh(σ)
        # the model's 2-D quadrature: 0.2 % at the shipped cell's c/2σ = 0.33, up to 1.4 % at 0.9-1.8
        assert reference_dx_m("physical", c, loc_m) == pytest.approx(rayleigh, rel=2e-3 if loc_m >= 0.3e-3 else 1.5e-2)
        # seated (the shipped tasks): the seat's E[max(0, z)] = σ / √(2π) in quadrature; a through-hole: none
        assert reference_dx_m("physical", c, loc_m, 0.0) == pytest.approx(
            np.hypot(reference_dx_m("physical", c, loc_m), sigma * norm.pdf(0.0)), rel=1e-9)
        assert reference_dx_m("physical", c, loc_m, np.inf) == reference_dx_m("physical", c, loc_m)
    # more localization error: a reference that presses more
    assert reference_dx_m("physical", c, 0.1e-3) < reference_dx_m("physical", c, 0.3e-3)
    ctx = EvaluationContext(task="t", clearance_m=c, reference_dx_m=reference_dx_m("physical", c, loc))
    ev = ThresholdEvaluator(inner=AifEvaluator())
    assert ev.dx_limit_for(ctx) == pytest.approx(0.2836e-3, rel=1e-3)


@pytest.mark.parametrize("task", ["peg_in_hole", "screwing", "connector_insertion"])
def test_default_threshold_under_the_physical_model_rejects_only_robots_worse_than_the_reference(task):
    """With the default model the reference robot carries the cell's localization error too, so the paper's
    robots are not all rejected (they all insert in the physics); the ones rejected are somewhere worse in Δx
    than the reference (iiwa everywhere: the stiffest; Panda on the peg and the connector: its stall and tilted
    tool, its friction lag, which the frictionless reference does not have), and the ones kept nowhere are."""
    from agile_core.cell import Cell

    run = Cell().run(task, evaluator="threshold")
    ref = run.context.reference_dx_m
    # every shipped task: 0.2 mm clearance, 0.3 mm localization, seated: wall 0.2836 mm ⊕ seat 0.1217 mm
    assert ref == pytest.approx(0.3086e-3, rel=1e-2)
    by = {r.name: r for r in run.report.robots}
    dx_max = {c.name: float(np.max(c.dx_m)) for c in run.candidates}
    assert run.report.chosen in ("panda", "ur5e")
    for name, r in by.items():
        if r.feasible:
            assert dx_max[name] <= ref, (name, dx_max[name], ref)
        else:
            assert dx_max[name] > ref and "reference robot" in r.reasons[-1], (name, r.reasons)
    assert not by["iiwa"].feasible  # the stiffest, with the highest hold force in the physics on every task

"""The baseline evaluator: worst-case displacement along the path."""

from __future__ import annotations

import json

import numpy as np
import pytest

import agile_baseline
from aif_paths import candidate, paper_candidates, path_from, peg_path, realized_path, spec
from agile_baseline.evaluator import BaselineEvaluator
from agile_core.errors import AgileError, ConfigError
from agile_core.interfaces import Candidate
from agile_core.plugins import PluginHost
from agile_core.registry import Registry


def test_registered_and_ranks_the_paper_robots():
    host = PluginHost(entry_points=False)
    host.add(agile_baseline, "baseline")
    ev = Registry.build(host).evaluator("baseline")
    nominal = peg_path(1.0)
    scores = ev.evaluate(nominal, paper_candidates(len(nominal)))
    np.testing.assert_allclose([s.score for s in scores], [0.075, 0.1, 0.1875], rtol=1e-12)  # Δx in mm
    assert all(s.probability is None for s in scores)
    json.dumps([s.model_dump() for s in scores])


def test_worst_point_includes_the_realized_residual():
    nominal = peg_path(1.0)
    n = len(nominal)
    off = np.zeros((n, 3))
    off[7] = [0.0, 0.2e-3, 0.0]  # one point 0.2 mm off
    dx = np.full(n, 0.1e-3)
    dx[20] = 0.25e-3  # configuration model: one posture is soft
    c = Candidate(spec("a"), realized_path("a", nominal.positions_m + off), dx)
    s = BaselineEvaluator().evaluate(nominal, [c])[0]
    assert s.breakdown["worst_point"] == 7 and s.score == pytest.approx(0.3)
    assert s.dx_mm == pytest.approx(0.25) and s.breakdown["max_off_path_mm"] == pytest.approx(0.2)
    s2 = BaselineEvaluator(include_residual=False).evaluate(nominal, [c])[0]
    assert s2.breakdown["worst_point"] == 20 and s2.score == pytest.approx(0.25)
    steps = BaselineEvaluator().step_scores(nominal, [c])
    assert steps.values[0].shape == (1, n - 1) and steps.values[0][0, 6] == pytest.approx(0.3)


def test_infeasible_and_bad_input():
    nominal = peg_path(1.0)
    n = len(nominal)
    s = BaselineEvaluator().evaluate(nominal, [candidate("x", 1e-4, n, feasible=False, reasons=["joint limit"])])[0]
    assert s.score is None and s.reasons == ["joint limit"]
    with pytest.raises(AgileError, match="at least 2"):
        BaselineEvaluator().evaluate(path_from([[0, 0, 0]]), [candidate("a", 1e-4, 1)])
    with pytest.raises(AgileError, match="displacement error"):
        BaselineEvaluator().evaluate(nominal, [candidate("a", np.nan, n)])
    from agile_core.registry import Registry

    with pytest.raises(ConfigError, match="evaluator 'baseline'; valid: include_residual"):
        Registry.build().evaluator("baseline", mode="paper")

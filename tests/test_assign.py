"""Assignment against a brute-force optimum on small random matrices."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from agile_core.assign import assign


def _brute_force(scores: np.ndarray, capacity: int):
    """Best (max #assigned, then min total) over every task -> robot-or-None map."""
    n_tasks, n_robots = scores.shape
    best = (-1, np.inf)
    for choice in itertools.product([None, *range(n_robots)], repeat=n_tasks):
        counts = np.bincount([c for c in choice if c is not None], minlength=n_robots)
        if (counts > capacity).any():
            continue
        if any(c is not None and not np.isfinite(scores[t, c]) for t, c in enumerate(choice)):
            continue
        n = sum(c is not None for c in choice)
        total = sum(scores[t, c] for t, c in enumerate(choice) if c is not None)
        if n > best[0] or (n == best[0] and total < best[1] - 1e-12):
            best = (n, total)
    return best


@pytest.mark.parametrize("seed", range(40))
@pytest.mark.parametrize("capacity", [1, 2])
def test_matches_brute_force(seed, capacity):
    rng = np.random.default_rng(seed)
    n_tasks, n_robots = rng.integers(1, 5), rng.integers(1, 4)
    scores = rng.normal(size=(n_tasks, n_robots)) * 10
    scores[rng.random(scores.shape) < 0.3] = np.nan
    plan = assign(scores, capacity)
    n_best, total_best = _brute_force(scores, capacity)
    assigned = [c for c in plan.robot_of_task if c is not None]
    assert len(assigned) == n_best
    assert max(np.bincount(assigned, minlength=n_robots), default=0) <= capacity
    np.testing.assert_allclose(plan.total_score, total_best if n_best else 0.0, atol=1e-9)
    for t, c in enumerate(plan.robot_of_task):
        assert c is None or np.isfinite(scores[t, c])


def test_infeasible_everywhere_assigns_nothing():
    plan = assign(np.full((2, 3), np.nan))
    assert plan.robot_of_task == [None, None] and plan.total_score == 0.0


def test_bad_inputs():
    with pytest.raises(ValueError, match="2-D"):
        assign(np.zeros(3))
    with pytest.raises(ValueError, match="capacity"):
        assign(np.zeros((2, 2)), capacity=0)

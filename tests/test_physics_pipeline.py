"""Physics check end to end: task geometry + robot plugin IK + simulation + comparison + CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agile_core.interfaces import NominalPath, Score
from agile_core.registry import default_registry
from agile_core.robots import load_robots
from agile_physics.run import RunResult
from agile_physics.simulate import PhysicsOptions, RobotSimulation, simulate_robot
from agile_physics.validate import compare


def _short_nominal(task, approach_m=0.008, n=12) -> NominalPath:
    """A straight approach to the task's assembled pose (part frame), for tests that must not need a policy."""
    z = np.linspace(approach_m, task.assembled_pos_m[2], n)
    pos = np.stack([np.zeros(n), np.zeros(n), z], axis=1)
    return NominalPath(task.name, "test", np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1)))


def _T_part(x=0.0, y=0.0, z=0.1):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


@pytest.mark.parametrize("name", ["panda", "ur5e", "iiwa"])
def test_short_run_per_robot_reports_finite_forces(name):
    reg = default_registry()
    task = reg.task("peg_in_hole")
    spec = load_robots([], reg.model_names())[name].spec
    sim = simulate_robot(task, spec, reg.robot_model(spec), _T_part(), runs=1, seed=3, nominal=_short_nominal(task))
    assert sim.feasible, sim.reasons
    (run,) = sim.runs
    assert run.status == "ok", run.reason
    s = sim.summary()
    for key in ("peak_contact_force_n", "mean_contact_force_n", "hold_contact_force_n", "rms_deviation_mm"):
        assert np.isfinite(s[key]) and s[key] >= 0.0, key
    assert s["runs"] == 1 and s["stable_runs"] == 1
    # 0.3 mm localization against a 0.1 mm radial gap: the run must have touched the part.
    assert s["touched_runs"] == 1
    assert len(run.localization_mm) == 3


def test_unreachable_robot_is_reported_not_simulated():
    reg = default_registry()
    task = reg.task("peg_in_hole")
    spec = load_robots([], reg.model_names())["panda"].spec
    sim = simulate_robot(task, spec, reg.robot_model(spec), _T_part(x=3.0), runs=2, nominal=_short_nominal(task))
    assert not sim.feasible and sim.reasons
    assert sim.runs == []
    assert sim.summary()["success_rate"] is None


def _sim(name, k, r, hold, touched=True):
    runs = [RunResult(seed=i, status="ok", success=True, touched=touched, peak_contact_force_n=2 * hold,
                      mean_contact_force_n=hold / 2, hold_contact_force_n=hold, rms_deviation_mm=0.1)
            for i in range(3)]
    return RobotSimulation("t", name, k, r, True, [], runs)


def _score(name, g):
    return Score(name=name, feasible=True, score=g, probability=None)


def test_compare_agrees_with_tau_one_when_orders_match():
    sims = [_sim("a", 1500, 0.1, 0.3), _sim("b", 2000, 0.1, 0.5), _sim("c", 2500, 0.15, 0.9)]
    v = compare("t", "aif", [_score("a", 1.0), _score("b", 2.0), _score("c", 3.0)], sims)
    assert v.verdict == "agrees" and v.agrees and v.chosen == v.physics_best == "a"
    assert v.kendall_tau == pytest.approx(1.0)
    v = compare("t", "aif", [_score("a", 3.0), _score("b", 2.0), _score("c", 1.0)], sims)
    assert v.verdict == "disagrees" and not v.agrees and v.kendall_tau == pytest.approx(-1.0)


def test_compare_is_inconclusive_when_nothing_touched():
    sims = [_sim("a", 1500, 0.1, 0.0, touched=False), _sim("b", 2000, 0.1, 0.0, touched=False)]
    v = compare("t", "aif", [_score("a", 1.0), _score("b", 2.0)], sims)
    assert v.verdict == "inconclusive" and v.agrees is False
    assert "touched" in v.note


def test_compare_excludes_unstable_runs_from_the_medians():
    sim = _sim("a", 1500, 0.1, 0.4)
    sim.runs.append(RunResult(seed=9, status="unstable", reason="NaN in the state at t = 0.1 s"))
    s = sim.summary()
    assert s["runs"] == 4 and s["stable_runs"] == 3 and s["unstable_runs"] == 1
    np.testing.assert_allclose(s["hold_contact_force_n"], 0.4)


def test_bad_options_are_usage_errors():
    from agile_core.errors import UsageError

    with pytest.raises(UsageError, match="joint friction 'sticky'"):
        PhysicsOptions(joint_friction="sticky")
    with pytest.raises(UsageError, match="localization_mm"):
        PhysicsOptions(localization_mm=-1)


def test_cli_simulate_unknown_robot_is_one_line_error(cli):
    res = cli("simulate", "peg_in_hole", "--robot", "ur6")
    assert res.exit_code == 1
    assert "unknown robot 'ur6'" in res.output and "panda" in res.output


def _nominal_file(tmp_path):
    task = default_registry().task("peg_in_hole")
    path = tmp_path / "nominal.npz"
    _short_nominal(task).save(path)
    return str(path)


def test_cli_simulate_json(cli, tmp_path):
    res = cli("simulate", "peg_in_hole", "--robot", "ur5e", "--runs", "1", "--json", "--nominal", _nominal_file(tmp_path))
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    for key in ("task", "robot", "runs", "success_rate", "peak_contact_force_n", "mean_contact_force_n",
                "rms_deviation_mm"):
        assert key in d
    assert d["task"] == "peg_in_hole" and d["robot"] == "ur5e" and d["runs"] == 1


def test_cli_simulate_infeasible_robot_is_reported(cli, tmp_path):
    res = cli("simulate", "peg_in_hole", "--robot", "panda", "--nominal", _nominal_file(tmp_path),
              "--target-pose", "3,0,0.1")
    assert res.exit_code == 0, res.output
    assert "infeasible" in res.output and "not simulated" in res.output


def test_cli_validate_json_side_by_side(cli, tmp_path):
    res = cli("validate", "peg_in_hole", "--robots", "panda,ur5e", "--runs", "1", "--json",
              "--nominal", _nominal_file(tmp_path))
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert [r["robot"] for r in d["robots"]] == ["panda", "ur5e"]
    for r in d["robots"]:
        assert r["feasible"] and r["score"] is not None and r["hold_contact_force_n"] is not None
        assert {r["rank_evaluator"], r["rank_physics"]} <= {1, 2}
    # the report is consistent with itself: chosen = lowest score, physics best = rank 1, verdict from both
    by = {r["robot"]: r for r in d["robots"]}
    assert d["chosen"] == min(by, key=lambda n: by[n]["score"])
    assert d["physics_best_tied"] == [n for n in by if by[n]["rank_physics"] == 1]
    assert d["agrees"] == (d["chosen"] in d["physics_best_tied"]) or d["verdict"] == "inconclusive"
    assert sum(r["probability"] for r in d["robots"]) == pytest.approx(1.0)
    assert sum(r["win_rate"] for r in d["robots"]) == pytest.approx(1.0)
    assert d["tv_distance"] == pytest.approx(0.5 * sum(abs(r["probability"] - r["win_rate"]) for r in d["robots"]))
    assert d["options"]["localization_mm"] == pytest.approx(0.3) and d["options"]["realization"] == "physical"


def _run(i, success, hold):
    return RunResult(seed=i, status="ok", success=success, touched=True, hold_contact_force_n=hold,
                     peak_contact_force_n=1.0, mean_contact_force_n=0.1, rms_deviation_mm=0.1)


def test_physics_ranking_is_success_first_then_hold_force_and_win_rate_counts_runs():
    # b presses least but fails half its runs; a succeeds always with 0.5 N; c succeeds always with 0.9 N
    sims = [RobotSimulation("t", "a", 1500, 0.1, True, [], [_run(i, True, 0.5) for i in range(4)]),
            RobotSimulation("t", "b", 800, 0.1, True, [], [_run(i, i % 2 == 0, 0.2) for i in range(4)]),
            RobotSimulation("t", "c", 2500, 0.1, True, [], [_run(i, True, 0.9) for i in range(4)])]
    v = compare("t", "aif", [Score(name=n, feasible=True, score=g, probability=p)
                             for n, g, p in (("a", 1.0, 0.5), ("b", 2.0, 0.5), ("c", 3.0, 0.0))], sims)
    ranks = {r["robot"]: r["rank_physics"] for r in v.rows}
    assert ranks == {"a": 1, "c": 2, "b": 3}  # success rate first
    assert v.physics_best == "a" and v.verdict == "agrees" and v.kendall_tau == pytest.approx(1 / 3)
    # per run: b wins the runs it succeeds in (0.2 N), a the others
    wr = {r["robot"]: r["win_rate"] for r in v.rows}
    assert wr == {"a": 0.5, "b": 0.5, "c": 0.0} and v.decided_runs == 4
    assert v.tv_distance == pytest.approx(0.0)


def test_a_disagreement_says_whether_the_physics_runs_separate_the_two_robots():
    """Chosen b, physics best a by median. Over 8 shared parts a does better on 4 and b on 4: the runs do not
    tell them apart (sign test p 1), and the note says so. Over 12 where a does better on 11: they do."""
    def pair(holds_a, holds_b):
        return [RobotSimulation("t", n, 1500, 0.1, True, [], [_run(i, True, h) for i, h in enumerate(hs)])
                for n, hs in (("a", holds_a), ("b", holds_b))]

    scores = [Score(name="a", feasible=True, score=2.0, probability=0.4),
              Score(name="b", feasible=True, score=1.0, probability=0.6)]
    v = compare("t", "aif", scores, pair([0.1, 0.1, 0.1, 0.1, 0.6, 0.6, 0.6, 0.6], [0.5] * 8))
    assert v.physics_best == "a" and v.verdict == "disagrees"
    assert v.separation == {"robots": ["b", "a"], "wins": [4, 4], "p_value": pytest.approx(1.0)}
    assert "does not separate a from b at these 8 runs" in v.note and "a did better on 4 parts, b on 4" in v.note
    v = compare("t", "aif", scores, pair([0.3] * 11 + [0.9], [0.5] * 12))
    assert v.verdict == "disagrees" and v.separation["wins"] == [1, 11] and v.separation["p_value"] < 0.01
    assert "separate" not in v.note
    v = compare("t", "aif", [Score(name="a", feasible=True, score=1.0, probability=0.6),
                             Score(name="b", feasible=True, score=2.0, probability=0.4)], pair([0.3] * 8, [0.5] * 8))
    assert v.verdict == "agrees" and v.separation is None


def test_win_rate_splits_ties_and_skips_runs_nobody_succeeded_in():
    sims = [RobotSimulation("t", "a", 1500, 0.1, True, [], [_run(0, True, 0.3), _run(1, False, 0.0)]),
            RobotSimulation("t", "b", 1500, 0.1, True, [], [_run(0, True, 0.3005), _run(1, False, 0.0)])]
    v = compare("t", "aif", [Score(name="a", feasible=True, score=1.0, probability=0.5),
                             Score(name="b", feasible=True, score=1.0, probability=0.5)], sims)
    assert v.decided_runs == 1 and [r["win_rate"] for r in v.rows] == [0.5, 0.5]


@pytest.mark.slow
def test_small_monte_carlo_the_evaluator_predicts_a_clear_stiffness_gap():
    """A real 4-run validation: UR5e at 1000 vs 5000 N/m, otherwise the same arm, on a short peg path. The
    physics must rank the soft one first (Hooke's law on the shared localization error), and so must the
    default evaluator, with the larger probability, within 0.25 TV of the measured win rate."""
    from agile_core.cell import Cell
    from agile_physics.validate import validate

    reg = default_registry()
    task = reg.task("peg_in_hole")
    import tempfile
    from pathlib import Path

    base = load_robots([], reg.model_names())["ur5e"].spec
    with tempfile.TemporaryDirectory() as tmp:
        for name, k in (("ur5e_k1000", 1000), ("ur5e_k5000", 5000)):
            spec = base.model_copy(update={"name": name, "stiffness_n_per_m": k})
            Path(tmp, f"{name}.yaml").write_text(json.dumps(spec.model_dump(mode="json", exclude_none=True)))
        cell = Cell(robots="ur5e_k1000,ur5e_k5000", robots_dir=[Path(tmp)])
        d = validate(cell, "peg_in_hole", runs=4, seed=1, nominal=_short_nominal(task)).as_dict()
    by = {r["robot"]: r for r in d["robots"]}
    assert by["ur5e_k1000"]["hold_contact_force_n"] < by["ur5e_k5000"]["hold_contact_force_n"]
    assert d["chosen"] == d["physics_best"] == "ur5e_k1000" and d["verdict"] == "agrees"
    assert by["ur5e_k1000"]["probability"] > by["ur5e_k5000"]["probability"]
    assert d["tv_distance"] <= 0.25


def test_cli_nominal_must_exist(cli):
    res = cli("simulate", "peg_in_hole", "--robot", "ur5e", "--nominal", "/nonexistent/nominal.npz")
    assert res.exit_code == 2
    assert "no such file" in res.output


def test_compare_is_inconclusive_when_the_physics_does_not_separate_robots():
    # Touched during the motion, but no robot is held against the part: all hold forces are zero.
    sims = [_sim("a", 1500, 0.1, 0.0), _sim("b", 2000, 0.1, 0.0), _sim("c", 2500, 0.15, 0.0)]
    v = compare("t", "aif", [_score("a", 1.0), _score("b", 2.0), _score("c", 3.0)], sims)
    assert v.verdict == "inconclusive" and v.agrees is False
    assert "ties" in v.note


def test_compare_tie_for_best_counts_the_chosen_robot():
    sims = [_sim("a", 1500, 0.1, 0.2), _sim("b", 2000, 0.1, 0.2), _sim("c", 2500, 0.15, 0.9)]
    v = compare("t", "aif", [_score("a", 2.0), _score("b", 1.0), _score("c", 3.0)], sims)
    assert v.verdict == "agrees" and v.physics_best == "b" and v.physics_best_tied == ["a", "b"]
    assert [r["rank_physics"] for r in v.rows] == [1, 1, 2]  # a tie shares the rank


def test_a_declared_near_tie_is_still_a_disagreement_but_says_so():
    """The connector's case: the evaluator picks a narrowly over b and declares the near-tie; the physics has b
    best. The verdict stays 'disagrees' (no goal post moved); the note says the tie was declared."""
    sims = [_sim("a", 1500, 0.1, 0.7), _sim("b", 2000, 0.1, 0.55), _sim("c", 2500, 0.15, 1.0)]
    scores = [Score(name=n, feasible=True, score=g, probability=p)
              for n, g, p in (("a", 1.0, 0.47), ("b", 2.0, 0.46), ("c", 3.0, 0.07))]
    v = compare("t", "aif", scores, sims)
    assert v.chosen == "a" and v.near_tie == ["b"] and v.physics_best == "b"
    assert v.verdict == "disagrees" and not v.agrees and "near-tie" in v.note
    assert v.as_dict()["near_tie"] == ["b"]
    # a confident wrong pick has no such note; its three runs (b better on all) cannot separate the two either
    scores[1] = Score(name="b", feasible=True, score=2.0, probability=0.1)
    v = compare("t", "aif", scores, sims)
    assert v.verdict == "disagrees" and v.near_tie == [] and "near-tie" not in v.note
    assert v.separation["wins"] == [0, 3] and "does not separate b from a" in v.note


def _robot(name, holds, successes=None):
    successes = successes or [True] * len(holds)
    return RobotSimulation("t", name, 1500, 0.1, True, [], [_run(i, s, h) for i, (h, s) in
                                                            enumerate(zip(holds, successes))])


def test_tau_interval_is_a_point_when_every_run_orders_the_robots_alike():
    from agile_physics.validate import tau_interval

    # every run: a < b < c, so every resample ranks them so
    sims = [_robot("a", [0.1, 0.2, 0.15, 0.12, 0.1]), _robot("b", [0.4, 0.5, 0.45, 0.42, 0.4]),
            _robot("c", [0.9, 1.0, 0.95, 0.9, 0.9])]
    assert tau_interval([1.0, 2.0, 3.0], sims) == [1.0, 1.0]
    assert tau_interval([3.0, 2.0, 1.0], sims) == [-1.0, -1.0]


def test_tau_interval_spans_both_signs_when_the_runs_split_the_robots():
    from agile_physics.validate import tau_interval

    # a is better in half the runs and b in the others: resamples rank them either way
    sims = [_robot("a", [0.2, 0.8, 0.2, 0.8, 0.2, 0.8]), _robot("b", [0.8, 0.2, 0.8, 0.2, 0.8, 0.2])]
    lo, hi = tau_interval([1.0, 2.0], sims)
    assert lo == -1.0 and hi == 1.0
    assert tau_interval([1.0, 2.0], sims) == [lo, hi]  # deterministic
    # failures count first, as in the ranking: b presses less but fails 4 of 6 runs, so all but 0.14 % of
    # resamples (those without a failed run) rank a first
    sims = [_robot("a", [0.5] * 6), _robot("b", [0.1] * 6, [True, False, False, False, True, False])]
    assert tau_interval([1.0, 2.0], sims) == [1.0, 1.0]
    assert tau_interval([2.0, 1.0], sims) == [-1.0, -1.0]


def test_tau_interval_leaves_out_robots_without_scores_or_runs():
    from agile_physics.validate import tau_interval

    sims = [_robot("a", [0.1, 0.2, 0.1, 0.2, 0.1]), _robot("b", [0.5, 0.6, 0.5, 0.6, 0.5]),
            RobotSimulation("t", "c", 1500, 0.1, False, ["x"], [])]
    assert tau_interval([1.0, 2.0, None], sims) == [1.0, 1.0]
    assert tau_interval([1.0, None, None], sims) is None
    # too few runs to resample: no interval rather than a degenerate one
    assert tau_interval([1.0, 2.0], [_robot("a", [0.1, 0.2]), _robot("b", [0.5, 0.6])]) is None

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
    assert d["verdict"] in ("agrees", "disagrees", "inconclusive")
    assert isinstance(d["agrees"], bool)
    for r in d["robots"]:
        assert r["feasible"] and r["score"] is not None and r["hold_contact_force_n"] is not None
        assert {r["rank_evaluator"], r["rank_physics"]} <= {1, 2}
    assert d["chosen"] in ("panda", "ur5e") and d["physics_best"] in ("panda", "ur5e")


def test_cli_nominal_must_exist(cli):
    res = cli("simulate", "peg_in_hole", "--robot", "ur5e", "--nominal", "/nonexistent/nominal.npz")
    assert res.exit_code == 2
    assert "no such file" in res.output


def test_compare_is_inconclusive_when_the_physics_does_not_separate_robots():
    # Touched during the motion, but no robot is held against the part: all hold forces are zero.
    sims = [_sim("a", 1500, 0.1, 0.0), _sim("b", 2000, 0.1, 0.0), _sim("c", 2500, 0.15, 0.0)]
    v = compare("t", "aif", [_score("a", 1.0), _score("b", 2.0), _score("c", 3.0)], sims)
    assert v.verdict == "inconclusive" and v.agrees is False
    assert "same" in v.note


def test_compare_tie_for_best_counts_the_chosen_robot():
    sims = [_sim("a", 1500, 0.1, 0.2), _sim("b", 2000, 0.1, 0.2), _sim("c", 2500, 0.15, 0.9)]
    v = compare("t", "aif", [_score("a", 2.0), _score("b", 1.0), _score("c", 3.0)], sims)
    assert v.verdict == "agrees" and v.physics_best == "b" and v.physics_best_tied == ["a", "b"]

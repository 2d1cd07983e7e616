"""Allocation end to end on the shipped tasks and the paper's robots."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from agile_core.cell import Cell, allocate, near_ties
from agile_core.interfaces import Score
from conftest import robot_yaml
from agile_core.registry import default_registry

TASKS = ["peg_in_hole", "screwing", "connector_insertion"]
PAPER_ROBOTS = ["panda", "ur5e", "iiwa"]



@pytest.fixture(scope="module")
def cell():
    return Cell()


@pytest.mark.parametrize("task", TASKS)
def test_paper_robots_choose_panda(cell, task):
    """The paper's model (``--realization paper``, eqs. 4-6, no localization) reproduces Fig. 8."""
    report = cell.run(task, realization="paper").report
    assert report.chosen == "panda", report.model_dump()
    assert report.realization == "paper" and report.localization_mm == 0.0
    by = {r.name: r for r in report.robots}
    assert set(by) == set(PAPER_ROBOTS)
    assert all(r.feasible for r in report.robots), [r.reasons for r in report.robots]
    # The paper's ranking, Fig. 8: Panda < UR5e < iiwa in G; P(best) sums to 1 and follows it.
    assert by["panda"].score < by["ur5e"].score < by["iiwa"].score
    assert sum(r.probability for r in report.robots) == pytest.approx(1.0)
    assert by["panda"].probability > by["ur5e"].probability > by["iiwa"].probability
    assert by["panda"].dx_mm == pytest.approx(0.075)
    assert by["iiwa"].dx_mm == pytest.approx(0.1875)


@pytest.mark.parametrize("task", TASKS)
def test_physical_default_counts_every_error_source(cell, task):
    """Default model: Δx is the expected hold force over k_ref from localization, repeatability and joint
    friction, so it is far above the paper's repeatability-only Δx, and the stiff, high-friction iiwa is last."""
    report = cell.run(task).report
    assert report.realization == "physical" and report.localization_mm == pytest.approx(0.3)
    by = {r.name: r for r in report.robots}
    assert by["iiwa"].score > max(by["panda"].score, by["ur5e"].score)
    assert all(0.2 < r.dx_mm < 1.0 for r in report.robots), [r.dx_mm for r in report.robots]
    p = {r.name: r.probability for r in report.robots}
    assert sum(p.values()) == pytest.approx(1.0)
    order = sorted(report.robots, key=lambda r: r.score)
    assert all(a.probability >= b.probability for a, b in zip(order, order[1:]))
    assert report.chosen == order[0].name
    # one source of truth: the cell's localization error is the physics check's default
    from agile_physics.simulate import PhysicsOptions

    assert PhysicsOptions().localization_mm == Cell().localization_mm == report.localization_mm


def _panda_base(cell):
    return next(r.spec for r in cell.robots if r.spec.name == "panda").base


def test_dropin_robot_that_is_more_compliant_and_accurate_wins(tmp_path, cell):
    """A soft arm with little joint friction (UR5e's 0.01 N·m) presses least: it wins (the physics: ur5e_600)."""
    base = next(r.spec for r in cell.robots if r.spec.name == "ur5e").base
    (tmp_path / "soft.yaml").write_text(
        robot_yaml(name="soft_ur5e", model="UR5e", k=800, x=0.05, pos=base.pos_m, yaw=base.rpy_deg[2])
    )
    report = allocate("peg_in_hole", robots_dir=[tmp_path])
    assert report.chosen == "soft_ur5e"
    assert {r.name for r in report.robots} == {*PAPER_ROBOTS, "soft_ur5e"}


def test_a_soft_arm_with_joint_friction_is_predicted_to_jam_in_a_deep_fit(tmp_path, cell):
    """Panda at 1000 N/m trails a tilt the 20 mm bore does not admit and jams (the physics: 0 of 8 runs);
    the shallow screw (8 mm engaged, 0.025 rad admitted) it still drives home."""
    base = _panda_base(cell)
    (tmp_path / "soft.yaml").write_text(
        robot_yaml(name="soft_panda", model="Panda", k=1000, x=0.1, pos=base.pos_m, yaw=base.rpy_deg[2])
    )
    peg = allocate("peg_in_hole", robots_dir=[tmp_path])
    by = {r.name: r for r in peg.robots}
    assert peg.chosen != "soft_panda"
    assert by["soft_panda"].score > max(by[n].score for n in PAPER_ROBOTS)
    assert by["soft_panda"].probability == pytest.approx(0.0, abs=1e-9)
    assert any("jam" in reason for reason in by["soft_panda"].reasons), by["soft_panda"].reasons
    screw = {r.name: r for r in allocate("screwing", robots_dir=[tmp_path]).robots}
    assert not any("jam" in reason for reason in screw["soft_panda"].reasons)
    assert screw["soft_panda"].score < screw["panda"].score


def test_unreachable_robot_is_excluded_with_its_reason(tmp_path):
    (tmp_path / "far.yaml").write_text(
        robot_yaml(name="far_panda", model="Panda", k=500, x=0.01, pos=[5.0, 0.0, 0.0], yaw=0)
    )
    report = allocate("peg_in_hole", robots_dir=[tmp_path], realization="paper")
    far = next(r for r in report.robots if r.name == "far_panda")
    assert not far.feasible and far.score is None and far.probability is None
    assert far.reasons and any("step" in reason for reason in far.reasons)
    assert report.chosen == "panda"


def test_no_robot_can_do_it_reports_null_and_every_reason(tmp_path, cli):
    (tmp_path / "far.yaml").write_text(
        robot_yaml(name="far_panda", model="Panda", k=500, x=0.01, pos=[5.0, 0.0, 0.0], yaw=0)
    )
    result = cli("allocate", "peg_in_hole", "--robots-dir", str(tmp_path), "--robots", "far_panda", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["chosen"] is None
    assert [r["name"] for r in data["robots"]] == ["far_panda"] and data["robots"][0]["reasons"]


def test_json_schema_one_and_many(cli):
    one = json.loads(cli("allocate", "peg_in_hole", "--realization", "paper", "--json").stdout)
    assert {"task", "evaluator", "chosen", "robots"} <= set(one)
    assert one["task"] == "peg_in_hole" and one["evaluator"] == "aif" and one["chosen"] == "panda"
    for r in one["robots"]:
        assert {"name", "feasible", "score", "probability", "reasons", "breakdown"} <= set(r)
    many = json.loads(cli("allocate", "peg_in_hole", "screwing", "--json").stdout)
    assert isinstance(many, list) and [m["task"] for m in many] == ["peg_in_hole", "screwing"]


def test_table_marks_the_chosen_robot(cli):
    result = cli("allocate", "screwing", "--realization", "paper")
    assert result.exit_code == 0, result.output
    assert "★panda" in result.stdout and "screwing: chosen panda" in result.stdout


def _score(name, p, feasible=True):
    return Score(name=name, feasible=feasible, score=None if p is None else 1.0 - p, probability=p)


def test_near_tie_is_every_robot_within_60_to_40_of_the_chosen():
    scores = [_score("a", 0.39), _score("b", 0.26), _score("c", 0.25), _score("d", 0.27), _score("e", None, False)]
    assert near_ties(scores, "a") == ["d", "b"]  # c: 0.39 : 0.25 is 61 : 39; best first
    assert near_ties(scores, None) == []
    assert near_ties([_score("a", 0.9), _score("b", 0.1)], "a") == []
    # an evaluator without probabilities never declares a tie
    assert near_ties([Score(name="a", feasible=True, score=1.0), Score(name="b", feasible=True, score=1.0)], "a") == []


def test_a_near_tie_is_reported_where_the_physics_cannot_separate_the_robots(cli):
    """Panda and UR5e on the connector: the physics' 8 runs split 3 : 5 at seed 0 and the seed swaps them,
    17 : 15 over 40 runs (physics.md §6); the report says it cannot choose instead of presenting either as a
    confident pick."""
    report = json.loads(cli("allocate", "connector_insertion", "--json").stdout)
    p = {r["name"]: r["probability"] for r in report["robots"]}
    pair = {"panda", "ur5e"}
    assert report["chosen"] in pair and report["near_tie"] == sorted(pair - {report["chosen"]}), p
    assert "iiwa" not in report["near_tie"], p
    table = cli("allocate", "connector_insertion").stdout
    assert f"connector_insertion: chosen {report['chosen']} — a near-tie with {report['near_tie'][0]}" in table


@pytest.mark.parametrize("task, best", [("peg_in_hole", "ur5e"), ("screwing", "panda")])
def test_the_physics_best_is_picked_where_the_physics_separates_the_robots(cli, task, best):
    """Over the physics' 40 independent runs (physics.md §6) UR5e is best on the peg (72 % of the runs; Panda
    20 %, the iiwa 8 %) and Panda on the screw (64 %; UR5e 35 %, the iiwa 1 %): the report picks the physics'
    best, not a near-tie, and puts the iiwa far behind. (Until the friction's lag at the hold the screw was a
    near-tie UR5e ≈ Panda, 0.425 each.)"""
    report = json.loads(cli("allocate", task, "--json").stdout)
    p = {r["name"]: r["probability"] for r in report["robots"]}
    assert report["chosen"] == best and report["near_tie"] == [], p
    assert p["iiwa"] < 0.5 * p[best], p


def test_success_first_arms_that_hang_on_the_lip_rank_behind_the_ones_that_never_do():
    """The physics ranks by success first: over its 40 runs on the connector `sawyer_900` hangs on the latch lip
    in 23, `panda_yaw150` in 6, the paper robots in none (physics.md §6). The model predicts the two to catch on
    52 % / 24 % of parts; G's end outcome puts `sawyer_900` last and `panda_yaw150` behind the Panda and the UR5e
    (it is within 20 nats of the iiwa, whose holds are the highest: physics.md §8). Without the end outcome (the
    path's steps only) G ranked both ahead of the iiwa."""
    from agile_aif.evaluator import AifEvaluator

    robots = [*PAPER_ROBOTS, "sawyer_900", "panda_yaw150"]
    cell = Cell(robots, [Path(__file__).resolve().parents[1] / "docs" / "physics_variants"])
    order = lambda run: [s.name for s in sorted(run.scores, key=lambda s: s.score)]  # noqa: E731
    scored = order(cell.run("connector_insertion"))
    assert scored[-1] == "sawyer_900" and set(scored[:2]) == {"panda", "ur5e"}, scored
    unscored = cell.run("connector_insertion", evaluator_options={"goal_preference_nats": None})
    assert order(unscored)[-1] == "iiwa", order(unscored)
    assert AifEvaluator().goal_preference_nats == 1000.0


def test_a_clear_pick_is_not_called_a_near_tie(cli):
    # where the probabilities separate them the pick is a clear one: the paper's Panda at 0.58 against 0.33
    paper = json.loads(cli("allocate", "peg_in_hole", "--realization", "paper", "--json").stdout)
    assert paper["chosen"] == "panda" and paper["near_tie"] == [], paper["robots"]


@pytest.mark.parametrize("evaluator", ["baseline", "threshold"])
def test_other_evaluators_allocate(cli, evaluator):
    data = json.loads(cli("allocate", "peg_in_hole", "--evaluator", evaluator, "--realization", "paper",
                          "--json").stdout)
    assert data["evaluator"] == evaluator
    feasible = [r for r in data["robots"] if r["feasible"]]
    assert data["chosen"] == min(feasible, key=lambda r: r["score"])["name"] == "panda"  # the paper's Δx order


def test_assign_spreads_tasks_over_robots(cli):
    result = cli("allocate", *TASKS, "--assign", "--realization", "paper", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    robots = [e["robot"] for e in data["plan"]]
    assert len(set(robots)) == 3  # capacity 1: three tasks, three different robots
    assert all(e["individual_best"] == "panda" for e in data["plan"])
    assert data["total_score"] >= data["individual_total_score"]
    data2 = json.loads(cli("allocate", *TASKS, "--assign", "--capacity", "3", "--realization", "paper",
                           "--json").stdout)
    assert [e["robot"] for e in data2["plan"]] == ["panda"] * 3
    assert data2["total_score"] == pytest.approx(data2["individual_total_score"])


BAD = [
    (["allocate", "peg_in_hol"], 1, "unknown task 'peg_in_hol'; available: connector_insertion, peg_in_hole, screwing"),
    (["allocate", "peg_in_hole", "--robots", "panda,ur6"], 1, "unknown robot 'ur6'; available: iiwa, panda, ur5e"),
    (["allocate", "peg_in_hole", "--target-pose", "1,2"], 2, "--target-pose '1,2': expected x,y,z or x,y,z,yaw_deg"),
    (["allocate", "peg_in_hole", "--target-pose", "a,b,c"], 2, "every value must be a number"),
    (["allocate", "peg_in_hole", "--robots", ","], 1, "no robots to evaluate"),
    (["allocate", "peg_in_hole", "--evaluator", "magic"], 1, "unknown evaluator 'magic'; available: aif, baseline"),
]


@pytest.mark.parametrize("args,code,message", BAD, ids=[" ".join(b[0][1:]) for b in BAD])
def test_bad_input(cli, args, code, message):
    result = cli(*args)
    assert result.exit_code == code, result.output
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr


def test_unwritable_record_fails_before_the_work(tmp_path, cli):
    target = tmp_path / "missing" / "x.rrd"
    result = cli("allocate", "peg_in_hole", "--record", str(target))
    assert result.exit_code == 2
    assert "does not exist" in result.stderr
    assert not target.parent.exists()


def test_recording_verifies_and_has_the_entities(tmp_path, cli):
    rrd = tmp_path / "a.rrd"
    png = tmp_path / "a.png"
    result = cli("allocate", "peg_in_hole", "--record", str(rrd), "--plot", str(png))
    assert result.exit_code == 0, result.output
    rerun = Path(sys.executable).parent / "rerun"  # the CLI bundled with rerun-sdk
    verify = subprocess.run([str(rerun), "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([str(rerun), "rrd", "print", str(rrd)], capture_output=True, text=True).stdout
    for entity in [
        "/world/peg_in_hole/part",
        "/world/peg_in_hole/nominal_path",
        "/world/peg_in_hole/robots/panda/tool_path",
        "/aif/panda/plane0",
        "/aif/iiwa/plane1",
        "/G_step/peg_in_hole/panda/plane1",
        "/joints/peg_in_hole/panda/joint1",
        "/world/robots/panda/links",
        "/G/peg_in_hole/panda",
        "/log",
    ]:
        assert entity in printed, entity
    assert png.stat().st_size > 10_000
    assert not list(tmp_path.glob("*.tmp*"))


@pytest.mark.parametrize("evaluator", ["baseline", "threshold"])
def test_recording_and_plot_with_evaluators_other_than_aif(tmp_path, cli, evaluator):
    """baseline scores without P(best) and has one row of per-step values, threshold may reject robots: the
    recording's choice text and the plot must not assume the AIF's probabilities or two planes."""
    rrd, png = tmp_path / "b.rrd", tmp_path / "b.png"
    result = cli("allocate", "peg_in_hole", "--evaluator", evaluator, "--record", str(rrd), "--plot", str(png))
    assert result.exit_code == 0, result.output
    assert rrd.stat().st_size > 10_000 and png.stat().st_size > 10_000
    from agile_core.recording import _choice_text

    report = allocate("peg_in_hole", evaluator=evaluator)
    text = _choice_text(report)
    assert text.startswith(report.choice_line()) and "G=" not in text
    assert ("P(best)" in text) == any(r.probability is not None for r in report.robots)


def test_recording_says_a_near_tie():
    from agile_core.recording import _choice_text

    report = allocate("connector_insertion")
    text = _choice_text(report)
    chosen = next(r for r in report.robots if r.name == report.chosen)
    assert text.startswith(f"connector_insertion: chosen {report.chosen} — a near-tie with {report.near_tie[0]}")
    assert f"P(best)={chosen.probability:.3f}" in text


def test_policy_option_rolls_out_the_given_policy(cli):
    policy = Path(default_registry().task("peg_in_hole").data_dir) / "policy.pt"
    data = json.loads(cli("allocate", "peg_in_hole", "--policy", str(policy), "--realization", "paper",
                          "--json").stdout)
    assert data["chosen"] == "panda" and len(data["policy_sha256"]) == 64
    wrong = cli("allocate", "screwing", "--policy", str(policy))
    assert wrong.exit_code == 1
    assert "policy was trained for task 'peg_in_hole', not 'screwing'" in wrong.stderr


def test_python_api_returns_the_pydantic_report():
    from agile_core.report import AllocationReport

    report = allocate("connector_insertion", robots=["panda", "iiwa"], evaluator="baseline")
    assert isinstance(report, AllocationReport)
    assert [r.name for r in report.robots] == ["panda", "iiwa"] and report.chosen == "panda"


def test_docs_example_runs():
    example = Path(__file__).resolve().parents[1] / "docs" / "examples" / "allocate_example.py"
    out = subprocess.run([sys.executable, str(example)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert f"peg_in_hole -> {allocate('peg_in_hole').chosen}" in out.stdout and "joint plan:" in out.stdout


def test_demo_allocates_every_task_and_writes_recording_and_plot(tmp_path, cli):
    result = cli("demo", "--out", str(tmp_path))
    assert result.exit_code == 0, result.output
    last = result.stdout.strip().splitlines()[-1]
    assert last.startswith("summary: ")
    cell = Cell()
    for task in TASKS:
        assert f"{task} → {cell.run(task).report.chosen}" in last
    assert (tmp_path / "demo.rrd").stat().st_size > 100_000
    assert (tmp_path / "demo.png").stat().st_size > 10_000


def test_evaluator_options_reach_the_evaluator(cli):
    data = json.loads(cli("allocate", "peg_in_hole", "--evaluator", "threshold", "-o", "dx_limit_m=0.00015",
                          "--realization", "paper", "--json").stdout)
    by = {r["name"]: r for r in data["robots"]}
    assert not by["iiwa"]["feasible"] and "exceeds the reference robot's" in by["iiwa"]["reasons"][0]
    assert by["panda"]["feasible"] and by["ur5e"]["feasible"] and data["chosen"] == "panda"
    bad = cli("allocate", "peg_in_hole", "-o", "cell_sise_m=1")
    assert bad.exit_code == 1 and "unknown option(s) cell_sise_m for evaluator 'aif'" in bad.stderr
    assert cli("allocate", "peg_in_hole", "-o", "bogus").exit_code == 2


def test_the_same_task_twice_is_refused(cli):
    result = cli("allocate", "peg_in_hole", "peg_in_hole", "--assign")
    assert result.exit_code == 2 and result.stdout == "", result.output
    assert result.stderr.strip() == "error: task 'peg_in_hole' is named more than once; name each task once"


def test_a_task_left_without_a_robot_says_why(cli):
    args = ["allocate", *TASKS, "--assign", "--robots", "panda,ur5e", "--realization", "paper"]
    data = json.loads(cli(*args, "--json").stdout)
    left = [e for e in data["plan"] if e["robot"] is None]
    assert len(left) == 1 and left[0]["unassigned_reason"] == "3 tasks, 2 robots × capacity 1; pass --capacity 2"
    assert all(e["unassigned_reason"] is None for e in data["plan"] if e["robot"] is not None)
    out = cli(*args).stdout
    assert f"{left[0]['task']}: unassigned — 3 tasks, 2 robots × capacity 1; pass --capacity 2" in out
    data = json.loads(cli(*args, "--capacity", "2", "--json").stdout)
    assert all(e["robot"] and e["unassigned_reason"] is None for e in data["plan"])


def test_unassigned_reasons_name_the_infeasible_and_the_taken_robot():
    import numpy as np

    from agile_core.assign import assign, unassigned_reasons

    def reasons(feasible, robots, capacity):
        S = np.where(np.array(feasible), 1.0, np.nan)  # score 1 where feasible
        return unassigned_reasons(S, robots, assign(S, capacity), capacity)

    # two tasks only panda can do, a third nobody can: 3 tasks fit 2 robots × 2, but not on panda alone
    got = reasons([[True, False], [True, False], [False, False]], ["panda", "ur5e"], 1)
    assert sorted(got, key=str) == sorted([None, "panda can do it but already takes 1 task; pass --capacity 2",
                                           "no robot can do it (see its reasons above)"], key=str), got
    assert reasons([[True, True]], ["panda", "ur5e"], 1) == [None]
"""Drop-in robot YAML: discovery, the paper's values, and one-line errors for bad input."""

from __future__ import annotations

import json

import pytest

from agile_core.robot_spec import RobotSpec

PAPER = {"panda": (1500.0, 0.1, "robosuite:Panda"), "ur5e": (2000.0, 0.1, "robosuite:UR5e"),
         "iiwa": (2500.0, 0.15, "robosuite:IIWA")}

GOOD = """\
name: {name}
model: robosuite:Sawyer
stiffness_n_per_m: 1800
repeatability_mm: 0.08
base:
  pos_m: [1.0, 0.0, 0.0]
  rpy_deg: [0, 0, 180]
"""


def test_shipped_robots_carry_the_papers_numbers(cli):
    result = cli("robots", "list", "--json")
    assert result.exit_code == 0, result.output
    rows = {r["name"]: r for r in json.loads(result.stdout)}
    assert set(rows) == set(PAPER)
    for name, (k, x, model) in PAPER.items():
        assert rows[name]["stiffness_n_per_m"] == k
        assert rows[name]["repeatability_mm"] == x
        assert rows[name]["model"] == model
        assert rows[name]["source"].endswith(f"robots/{name}.yaml")
        # JSON keys are the YAML field names plus "source".
        assert set(rows[name]) == set(RobotSpec.model_fields) | {"source"}


def test_dropin_via_env_path_appears_without_code_change(tmp_path, monkeypatch, cli):
    (tmp_path / "sawyer.yaml").write_text(GOOD.format(name="sawyer_cell2"))
    monkeypatch.setenv("AGILE_ROBOTS_PATH", str(tmp_path))
    rows = {r["name"]: r for r in json.loads(cli("robots", "list", "--json").stdout)}
    assert rows["sawyer_cell2"]["stiffness_n_per_m"] == 1800
    assert rows["sawyer_cell2"]["source"] == str(tmp_path / "sawyer.yaml")


def test_dropin_via_robots_dir_in_table(tmp_path, cli):
    (tmp_path / "s.yaml").write_text(GOOD.format(name="sawyer_b"))
    result = cli("robots", "list", "--robots-dir", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "sawyer_b" in result.stdout and "robosuite:Sawyer" in result.stdout


BAD = [
    ("malformed.yaml", "name: x\nmodel: [robosuite:Panda\n", r"malformed\.yaml: malformed YAML at line \d+, column \d+"),
    ("extra.yaml", GOOD.format(name="e") + "payload_kg: 3\n",
     r"extra\.yaml: unknown field 'payload_kg'; valid fields: name, model, stiffness_n_per_m"),
    ("zero_k.yaml", GOOD.format(name="z").replace("1800", "0"),
     r"zero_k\.yaml: stiffness_n_per_m: input should be greater than 0, got 0"),
    ("neg_k.yaml", GOOD.format(name="z").replace("1800", "-5"),
     r"neg_k\.yaml: stiffness_n_per_m: input should be greater than 0, got -5"),
    ("neg_x.yaml", GOOD.format(name="z").replace("0.08", "-0.1"),
     r"neg_x\.yaml: repeatability_mm: input should be greater than or equal to 0, got -0\.1"),
    ("unknown_model.yaml", GOOD.format(name="u").replace("robosuite:Sawyer", "robosuite:UR6"),
     r"unknown_model\.yaml: model: unknown robot model 'robosuite:UR6'; available: .*robosuite:Panda"),
    ("bad_base.yaml", GOOD.format(name="b").replace("[1.0, 0.0, 0.0]", "[1.0, 0.0]"),
     r"bad_base\.yaml: base\.pos_m: list should have at least 3 items"),
    ("missing.yaml", "name: m\nmodel: robosuite:Panda\nrepeatability_mm: 0.1\n",
     r"missing\.yaml: stiffness_n_per_m: required field is missing"),
    # a typo'd key also leaves its field missing: the typo is what the message names
    ("typo.yaml", GOOD.format(name="t").replace("stiffness_n_per_m", "stifness_n_per_m"),
     r"typo\.yaml: unknown field 'stifness_n_per_m' — did you mean 'stiffness_n_per_m'\? \(valid fields: name,"),
    ("typo_base.yaml", GOOD.format(name="t").replace("pos_m", "posm", 1),
     r"typo_base\.yaml: unknown field 'base\.posm' — did you mean 'pos_m'\?"),
    # the pattern is quoted as written, not lowercased
    ("no_family.yaml", GOOD.format(name="n").replace("robosuite:Sawyer", "Sawyer"),
     r"no_family\.yaml: model: string should match pattern '\^\[A-Za-z0-9_\\-\]\+:.*got 'Sawyer'; "
     r"did you mean 'robosuite:Sawyer'\?$"),
    ("model_case.yaml", GOOD.format(name="c").replace("robosuite:Sawyer", "robosuite:sawyer"),
     r"model_case\.yaml: model: unknown robot model 'robosuite:sawyer'; available: .*; "
     r"did you mean 'robosuite:Sawyer'\?$"),
]


@pytest.mark.parametrize("filename,content,message", BAD, ids=[b[0] for b in BAD])
def test_bad_robot_yaml_gives_one_line_error(tmp_path, cli, filename, content, message):
    (tmp_path / filename).write_text(content)
    result = cli("robots", "list", "--robots-dir", str(tmp_path))
    assert result.exit_code == 1
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert lines[0].startswith("error: ")
    import re

    assert re.search(message, lines[0]), lines[0]


def test_duplicate_robot_name_across_folders(tmp_path, cli):
    (tmp_path / "other_panda.yaml").write_text(GOOD.format(name="panda"))
    result = cli("robots", "list", "--robots-dir", str(tmp_path))
    assert result.exit_code == 1
    assert "other_panda.yaml: name: robot 'panda' is already defined in" in result.stderr
    assert "robots/panda.yaml; rename one of them" in result.stderr


def test_missing_robots_dir_is_an_error(tmp_path, cli):
    result = cli("robots", "list", "--robots-dir", str(tmp_path / "nope"))
    assert result.exit_code == 1
    assert "no such directory" in result.stderr


def test_schema_robot_is_the_pydantic_json_schema(cli):
    result = cli("schema", "robot")
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    assert schema == RobotSpec.model_json_schema()
    assert schema["additionalProperties"] is False
    assert schema["properties"]["stiffness_n_per_m"]["exclusiveMinimum"] == 0


def test_unknown_schema_is_a_usage_error(cli):
    result = cli("schema", "printer")
    assert result.exit_code == 2
    assert "unknown schema 'printer'; available: robot" in result.stderr


def test_unknown_command_is_a_usage_error(cli):
    assert cli("frobnicate").exit_code == 2

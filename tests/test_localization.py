"""The part-localization error counted in Δx (``--localization-mm``), beside the paper's repeatability-only Δx."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agile_core.deviation import realize
from agile_core.robot_spec import RobotSpec

PAPER = [("panda", 1500, 0.1), ("ur5e", 2000, 0.1), ("iiwa", 2500, 0.15)]


def _specs():
    return [RobotSpec(name=n, model="robosuite:Panda", stiffness_n_per_m=k, repeatability_mm=x) for n, k, x in PAPER]


def test_static_model_adds_the_shared_error_before_eqs_4_to_6():
    dx = realize(_specs(), [None] * 3, [], model="static", direction_world=np.zeros((5, 3)), localization_m=0.3e-3)
    # F_i = k_i (x_i + e), k_ref = 2000 N/m: 1500·0.4, 2000·0.4, 2500·0.45 over 2000.
    np.testing.assert_allclose([d[0] for d in dx], [0.3e-3, 0.4e-3, 0.5625e-3])
    paper = realize(_specs(), [None] * 3, [], model="static", direction_world=np.zeros((5, 3)))
    np.testing.assert_allclose([d[0] for d in paper], [0.075e-3, 0.1e-3, 0.1875e-3])


def test_negative_localization_is_refused():
    with pytest.raises(ValueError, match="localization error"):
        realize(_specs(), [None] * 3, [], direction_world=np.zeros((2, 3)), localization_m=-1e-4)


def test_allocate_reports_it(cli):
    """The physical model (default): the cell's localization error dominates Δx; more of it, larger Δx and G."""
    runs = {loc: json.loads(cli("allocate", "peg_in_hole", "--localization-mm", loc, "--json").stdout)
            for loc in ("0.1", "0.3", "0.6")}
    assert [runs[k]["localization_mm"] for k in runs] == [0.1, 0.3, 0.6]
    for name in ("panda", "ur5e", "iiwa"):
        dx = [next(r for r in runs[k]["robots"] if r["name"] == name)["dx_mm"] for k in runs]
        assert dx[0] < dx[1] < dx[2], (name, dx)
    paper = json.loads(cli("allocate", "peg_in_hole", "--realization", "paper", "--localization-mm", "0.6",
                           "--json").stdout)
    assert paper["localization_mm"] == 0.0  # the paper counts the robot's repeatability only
    assert {r["name"]: r["dx_mm"] for r in paper["robots"]}["panda"] == pytest.approx(0.075)
    bad = cli("allocate", "peg_in_hole", "--localization-mm", "-1")
    assert bad.exit_code == 2 and "must be a finite error >= 0 mm" in bad.stderr

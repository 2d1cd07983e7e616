"""The controller's quasi-static stick-slip (agile_core.stick_slip): the joints the path barely turns stick."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from agile_core.stick_slip import _lasso
from conftest import robot_yaml


def test_each_step_is_the_least_spring_energy_plus_friction_work():
    """The coordinate descent finds the minimum of ½ dᵀKd − τᵀd + Σ f|d| (checked against a general minimizer),
    and a joint whose push is inside its band stays exactly still."""
    rng = np.random.default_rng(3)
    for dof in (6, 7):
        A = rng.normal(size=(dof, dof))
        K = A @ A.T + 0.5 * np.eye(dof)
        tau = rng.normal(size=dof)
        f = rng.uniform(0.05, 0.8, dof)
        d = _lasso(K, tau, f, np.zeros(dof))
        def energy(x, K=K, tau=tau, f=f):
            return 0.5 * x @ K @ x - tau @ x + f @ np.abs(x)

        ref = minimize(energy, np.zeros(dof), method="Powell", options={"xtol": 1e-12, "ftol": 1e-14, "maxiter": 200000})
        assert energy(d) <= ref.fun + 1e-9
        # optimality: a still joint's push is inside its band, a moving one's is exactly the band
        g = tau - K @ d
        still = d == 0
        assert np.all(np.abs(g[still]) <= f[still] + 1e-9)
        np.testing.assert_allclose(g[~still], f[~still] * np.sign(d[~still]), atol=1e-9)


@pytest.mark.parametrize("pos, yaw, inserts", [((0.0, -0.6, 0.0), 90, False), ((-0.519615, -0.3, 0.0), 30, True)])
def test_where_the_panda_stands_decides_the_jam_as_in_the_physics(tmp_path, pos, yaw, inserts):
    """A Panda at 900 N/m jams on the peg in 8 of 8 physics runs at the shipped Panda's base pose and inserts in
    8 of 8 standing 60° further round the part (docs/physics.md §8): at the second pose the path barely turns
    joints 1 and 7, which stick, and the tool trails 9-12 mrad of tilt instead of 16-18 (the bore admits 10)."""
    from agile_core.cell import Cell

    (tmp_path / "p.yaml").write_text(robot_yaml(name="p900", k=900, pos=pos, yaw=yaw))
    run = Cell(["p900"], [tmp_path]).run("peg_in_hole")
    jam = any("jam" in r for r in run.report.robots[0].reasons)
    assert jam is not inserts, run.report.robots[0].reasons

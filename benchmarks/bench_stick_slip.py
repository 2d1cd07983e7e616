"""The stick-slip along the solved path (agile_core.stick_slip): the exact active set vs 60 coordinate-descent sweeps.

For the shipped robots (robots/*.yaml) on the three shipped tasks, the solved paths of a real allocation
(``Cell.run``) go through ``deviation._tool_turn`` as ``realize_details`` calls it (its cache emptied before
each call), once with the step solver as shipped (the active set, exact) and once with the coordinate
descent it replaced (60 warm-started sweeps per solve, not converged on a third of the paper robots' steps).
Everything else (kinematics, inertia, rotation vectors, the warm starts) is shared, so the ratio is the
solver's alone (before the active set the path point also cost scipy Rotation objects, ~0.2 ms, and the
descent was warm-started from the other re-linearization's step).
Time = milliseconds per path point (median of repeats after a warm-up); the differences are the largest
between the two solvers' lag (m) and turn (rad) over the path.

Run: .venv/bin/python benchmarks/bench_stick_slip.py [--repeats 5]
The last line is the JSON summary (ratio > 1: ours is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the other benchmarks

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agile_core import deviation, stick_slip  # noqa: E402
from agile_core.cell import Cell  # noqa: E402
from timing import timed  # noqa: E402

TASKS = ("peg_in_hole", "screwing", "connector_insertion")
PEER_SWEEPS = 60  # the coordinate descent's sweeps per solve before the active set (its LASSO_SWEEPS)


def _peer_lasso(Kq, tau, f, start):
    return stick_slip._coordinate_descent(Kq, tau, f, start, sweeps=PEER_SWEEPS)


def stick_slip_of(run, i: int):
    """A callable giving ((n, 3) lag m, (n, 3) turn rad) of robot i of ``run``, as realize_details computes it."""
    spec, rm, path = run.robots[i].spec, run.models[i], run.paths[i]
    f = deviation.joint_frictionloss_nm(spec, rm)
    M = deviation.joint_inertia_kgm2(rm, path.q)

    def call():
        deviation._TURN_CACHE.clear()
        return deviation._tool_turn(rm, spec, path, f, spec.stiffness_n_per_m, M)
    return call


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    cell = Cell()
    rows = []
    for task in TASKS:
        run = cell.run(task)
        for i, robot in enumerate(run.robots):
            call = stick_slip_of(run, i)
            n = len(run.paths[i].q)
            t_ours, (lag, turn) = timed(call, args.repeats)
            ours_lasso = stick_slip._lasso
            stick_slip._lasso = _peer_lasso
            try:
                t_peer, (lag_peer, turn_peer) = timed(call, args.repeats)
            finally:
                stick_slip._lasso = ours_lasso
            rows.append({"task": task, "robot": robot.spec.name, "points": n,
                         "ours_ms_per_point": t_ours / n * 1e3, "peer_ms_per_point": t_peer / n * 1e3,
                         "max_lag_diff_m": float(np.abs(lag - lag_peer).max()),
                         "max_turn_diff_rad": float(np.abs(turn - turn_peer).max())})
            r = rows[-1]
            print(f"{task:20s} {r['robot']:6s} {n:4d} points  active set {r['ours_ms_per_point']:.2f} ms/pt"
                  f"   coordinate descent {r['peer_ms_per_point']:.2f} ms/pt"
                  f"   max diff {r['max_lag_diff_m']:.1e} m {r['max_turn_diff_rad']:.1e} rad")
    points = sum(r["points"] for r in rows)
    ours = sum(r["ours_ms_per_point"] * r["points"] for r in rows) / points
    peer = sum(r["peer_ms_per_point"] * r["points"] for r in rows) / points
    print(json.dumps({
        "bench": "stick_slip", "ours": round(ours, 3), "peer": round(peer, 3),
        "unit": "ms per path point (all robots x tasks, 1 core)", "ratio": round(peer / ours, 3), "better": "lower",
        "notes": f"active set vs {PEER_SWEEPS}-sweep coordinate descent on {points} points; largest differences "
                 f"{max(r['max_lag_diff_m'] for r in rows):.1e} m, {max(r['max_turn_diff_rad'] for r in rows):.1e} rad "
                 f"(the descent's, not converged)",
    }))


if __name__ == "__main__":
    main()

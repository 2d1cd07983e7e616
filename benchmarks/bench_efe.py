"""EFE evaluation: our batched separable engine vs the same G computed with pymdp 0.0.7.1's functions in a loop.

Both sides evaluate 3 robots (the paper's Panda, UR5e, iiwa: Δx 0.075, 0.1,
0.1875 mm) on one 200-step synthetic peg-in-hole path (40 mm approach, 20 mm
insertion, lateral wiggle), both projection planes, all windows, in the
default model (eq. 7/8 'paper' mode, constant noise, the task grid for a 0.2 mm
clearance, the distance preference). The peer shares our discretization (windows,
cells) and rolls the dense N²-state grid forward with numpy (kron'd B and A),
then calls ``control.get_expected_obs`` and ``control.calc_states_info_gain``
per robot, plane and step (the utility with scipy's exact ``log_softmax``:
pymdp's floors C at 1e-16), which is how a pymdp user would get the same
numbers; the run checks that both totals agree.

"ours" is the median wall time of ``AifEvaluator.evaluate`` including the
discretization of the path (cache cleared each call); the warm number (path
already discretized, as in a repeated allocation) is in the notes. A scaling
table (path length 50…2000 steps; robots 3…1000) is printed before the JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from agile_aif import efe
from agile_aif.discretize import PLANE_COORDS
from agile_aif.evaluator import AifEvaluator
from agile_core.interfaces import Candidate, EvaluationContext, NominalPath
from agile_core.deviation import force_normalized_dx_m
from agile_core.robot_spec import RobotSpec
from timing import median_time

PAPER = {"panda": (1500.0, 0.10), "ur5e": (2000.0, 0.10), "iiwa": (2500.0, 0.15)}
CTX = EvaluationContext(task="bench_peg", clearance_m=0.2e-3)  # the shipped tasks' diametral clearance


def peg_path(n_steps: int) -> NominalPath:
    """n_steps steps: two thirds approach from 40 mm above the hole, one third 20 mm into it."""
    n = n_steps + 1
    s = np.linspace(0.0, 1.0, n)
    z = 40e-3 - 60e-3 * s
    rng = np.random.default_rng(0)
    x = 0.3e-3 * np.sin(3 * s) * (1 - s)
    y = 0.2e-3 * np.cos(2 * s) * (1 - s) + rng.normal(0.0, 2e-5, n)
    pos = np.stack([x, y, z + 0.1], axis=1)
    return NominalPath("bench_peg", "0" * 64, np.arange(n) * 0.1, pos, np.tile([1.0, 0, 0, 0], (n, 1)), "world")


def candidates(n_points: int, n_robots: int) -> list[Candidate]:
    names = list(PAPER)
    rng = np.random.default_rng(1)
    out = []
    for r in range(n_robots):
        if r < 3:
            k, rep = PAPER[names[r]]
        else:  # more robots: catalogue-like values round the paper's
            k, rep = rng.uniform(1000, 3000), rng.uniform(0.03, 0.2)
        spec = RobotSpec(name=f"r{r}", model="robosuite:Panda", stiffness_n_per_m=k, repeatability_mm=rep)
        out.append((spec, k, rep))
    dx = force_normalized_dx_m([k for _, k, _ in out], [rep * 1e-3 for _, _, rep in out])
    return [Candidate(spec=s, path=None, dx_m=np.full(n_points, d)) for (s, _, _), d in zip(out, dx)]


def run_ours(ev: AifEvaluator, nominal: NominalPath, cands: list[Candidate], cold: bool):
    def f():
        if cold:
            ev._cache.clear()
        return ev.evaluate(nominal, cands, CTX)

    return f


def pymdp_G(ev: AifEvaluator, nominal: NominalPath, cands: list[Candidate]) -> np.ndarray:
    """The same G, per robot, with pymdp's functions (the default: paper mode, constant noise, task grid).

    pymdp floors softmax(C) at 1e-16, which the distance preference's far cells are below: the utility is taken
    with scipy's exact log_softmax; rollout, expected observations and info gain are pymdp's.
    """
    from pymdp import control, utils
    from scipy.special import log_softmax

    ev.evaluate(nominal, cands, CTX)
    grid = ev.last_grid
    win = ev.windows(nominal.positions_m, grid)
    n, m, c = grid.state_cells, grid.obs_cells, grid.cell_size_m
    lam = ev.preference_cost_nats
    o_ax = np.arange(m)
    A1 = efe.overlap_matrix(n, m)
    A_obj = utils.to_obj_array(np.kron(A1, A1))
    coords = win.axes.coords(nominal.positions_m)  # the nominal is every robot's realized path here
    rel = coords[win.seg_index] + win.seg_frac[:, None] * (coords[win.seg_index + 1] - coords[win.seg_index])
    totals = np.zeros(len(cands))
    for r, cand in enumerate(cands):
        sig = np.sqrt((cand.dx_m[0] / c) ** 2 + 1.0 / 12.0)  # Δx in cells + one cell's quantization
        for p, (du, dv) in enumerate(PLANE_COORDS):
            for w in range(win.n_windows):
                st = win.start[w]
                cells = [int(np.clip(np.floor((rel[st, d] - win.lo_m[d, w]) / c), 0, n - 1)) for d in (du, dv)]
                obs = [int(np.clip(np.floor((rel[st, d] - win.lo_m[d, w]) / win.obs_cell_size_m), 0, m - 1)) for d in (du, dv)]
                D = np.kron(
                    efe.transition_matrices(np.array(0), np.array(sig), n)[:, cells[1]],
                    efe.transition_matrices(np.array(0), np.array(sig), n)[:, cells[0]],
                )
                o = np.zeros(m * m)
                o[obs[1] * m + obs[0]] = 1.0
                s1 = efe.paper_initial_state(D, np.kron(A1, A1), o)  # eq. 7
                steps = np.flatnonzero(win.window_of == w)
                qs = []
                C = np.empty((m * m, len(steps)))
                for k, t in enumerate(steps):
                    tot = [win.cell_to[d, t] - win.cell_start[d, w] for d in (du, dv)]
                    B = np.kron(
                        efe.transition_matrices(np.array(tot[1]), np.array(sig), n),
                        efe.transition_matrices(np.array(tot[0]), np.array(sig), n),
                    )
                    qs.append(utils.to_obj_array(efe.paper_step(B, s1)))  # eq. 8, constant noise
                    C[:, k] = -lam * (np.abs(o_ax - win.obs_to[dv, t])[:, None]
                                      + np.abs(o_ax - win.obs_to[du, t])[None, :]).ravel()
                qo = control.get_expected_obs(qs, A_obj)
                utility = sum(float(q[0] @ log_softmax(C[:, k])) for k, q in enumerate(qo))
                neg = utility + control.calc_states_info_gain(A_obj, qs)
                totals[r] += -neg
    return totals


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--peer-repeats", type=int, default=3)
    args = ap.parse_args()

    nominal = peg_path(200)
    cands = candidates(len(nominal), 3)
    ev = AifEvaluator()
    t_cold = median_time(run_ours(ev, nominal, cands, cold=True), args.repeats, number=20)
    t_warm = median_time(run_ours(ev, nominal, cands, cold=False), args.repeats, number=20)
    G_ours = np.array([s.score for s in ev.evaluate(nominal, cands, CTX)])
    t0 = time.perf_counter()
    G_peer = pymdp_G(ev, nominal, cands)
    first = time.perf_counter() - t0
    t_peer = statistics.median([first] + [median_time(lambda: pymdp_G(ev, nominal, cands), 1) for _ in range(args.peer_repeats - 1)])
    rel_err = float(np.max(np.abs(G_ours - G_peer) / np.abs(G_peer)))
    grid = ev.last_grid
    win = ev.windows(nominal.positions_m, grid)
    print(f"3 robots x {len(nominal) - 1} steps ({win.n_steps} sub-steps, {win.n_windows} windows, 2 planes)")
    print(f"  ours  cold {t_cold * 1e3:8.3f} ms   warm {t_warm * 1e3:8.3f} ms   G = {np.round(G_ours, 3).tolist()}")
    print(f"  pymdp      {t_peer * 1e3:8.1f} ms                    G = {np.round(G_peer, 3).tolist()}")
    print(f"  max relative difference {rel_err:.2e}; speed-up {t_peer / t_cold:,.0f}x (cold), {t_peer / t_warm:,.0f}x (warm)")
    if rel_err > 1e-6:
        raise SystemExit(f"ours and pymdp disagree: relative difference {rel_err:.2e}")

    print("\nscaling (ours, cold, median ms; paper mode, constant noise | accumulating)")
    print(f"{'steps':>6} {'robots':>6} {'sub-steps':>9} {'windows':>7} {'constant':>9} {'accum.':>9}")
    ev_acc = AifEvaluator(noise="accumulating")
    for steps, robots in [(50, 3), (100, 3), (200, 3), (500, 3), (1000, 3), (2000, 3), (200, 10), (200, 100), (200, 1000)]:
        nom = peg_path(steps)
        cs = candidates(len(nom), robots)
        reps = 5 if robots * steps <= 3000 else 3
        num = 5 if robots * steps <= 3000 else 1
        tc = median_time(run_ours(ev, nom, cs, cold=True), reps, number=num)
        ta = median_time(run_ours(ev_acc, nom, cs, cold=True), reps, number=num)
        w = ev.windows(nom.positions_m, ev.last_grid)
        print(f"{steps:>6} {robots:>6} {w.n_steps:>9} {w.n_windows:>7} {tc * 1e3:>9.3f} {ta * 1e3:>9.3f}")

    print(json.dumps({
        "bench": "efe",
        "ours": round(t_cold * 1e3, 4),
        "peer": round(t_peer * 1e3, 2),
        "unit": "ms per evaluation (3 robots x 200 steps, both planes, all windows)",
        "ratio": round(t_peer / t_cold, 1),
        "better": "lower",
        "notes": (
            f"default: paper mode, constant noise, task grid {grid.state_cells}x{grid.state_cells} state cells of "
            f"{grid.cell_size_m * 1e3:.3g} mm, {grid.obs_cells}x{grid.obs_cells} obs cells, {win.n_windows} windows; ours includes the "
            f"path discretization (warm {t_warm * 1e3:.3f} ms); peer = dense N²-state numpy rollout + "
            f"pymdp.control get_expected_obs/calc_states_info_gain (utility by scipy log_softmax) per robot, plane and "
            f"window; totals agree to {rel_err:.1e} relative"
        ),
    }))


if __name__ == "__main__":
    main()

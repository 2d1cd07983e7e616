"""Cross-checks against pymdp 0.0.7.1 (numpy API: pymdp.maths, pymdp.control).

pymdp returns the *negative* EFE, excludes the current step (it rolls states
forward from qs with B and scores only the predicted steps), and re-applies a
softmax to C followed by ``log(x + 1e-16)``; its state info gain uses
``log(x + exp(-16))`` and skips states below ``exp(-16)``. Mirroring those
constants the values agree to 1e-10; with our own convention to 1e-4.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pymdp")
from pymdp import control, maths, utils  # noqa: E402

from aif_paths import paper_candidates, peg_path  # noqa: E402
from agile_aif import efe  # noqa: E402
from agile_aif.evaluator import AifEvaluator  # noqa: E402
from agile_core.interfaces import EvaluationContext  # noqa: E402
from scipy.special import log_softmax  # noqa: E402
from scipy.stats import norm  # noqa: E402


def pymdp_G(A: np.ndarray, qs_list: list[np.ndarray], C: np.ndarray) -> float:
    """Our G (risk + ambiguity, summed over steps) computed by pymdp's functions."""
    qo = control.get_expected_obs([utils.to_obj_array(s) for s in qs_list], utils.to_obj_array(A))
    Cobj = utils.to_obj_array(C)
    return -(control.calc_expected_utility(qo, Cobj) + control.calc_states_info_gain(utils.to_obj_array(A), [utils.to_obj_array(s) for s in qs_list]))


def obj(*arrays) -> np.ndarray:
    """pymdp's object array of factors (utils.to_obj_array would squeeze a single action axis)."""
    out = np.empty(len(arrays), dtype=object)
    for i, a in enumerate(arrays):
        out[i] = a
    return out


def random_model(rng, n_obs, n_state):
    A = rng.random((n_obs, n_state)) ** 3
    A /= A.sum(axis=0)
    s = rng.dirichlet(np.ones(n_state))
    C = rng.normal(0, 2, n_obs)  # raw log-preferences
    return A, s, C


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("shape", [(8, 10), (49, 100), (64, 100), (3, 3)])
def test_random_step_mirroring_pymdp_constants(seed, shape):
    rng = np.random.default_rng(seed)
    A, s, C = random_model(rng, *shape)
    ln_C = np.log(maths.softmax(C) + 1e-16)  # what pymdp does to C
    G, _, _ = efe.efe(A, s, ln_C, eps=1e-16, eps_ambiguity=np.exp(-16))
    np.testing.assert_allclose(G, pymdp_G(A, [s], C), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_random_step_with_our_convention(seed):
    rng = np.random.default_rng(seed)
    A, s, C = random_model(rng, 64, 100)
    G, _, _ = efe.efe(A, s, efe.log_softmax(C))  # ours: log-softmax, EPS everywhere
    np.testing.assert_allclose(G, pymdp_G(A, [s], C), rtol=1e-4, atol=1e-4)


def test_sparse_A_and_peaked_states():
    """Zeros in A and s (the grid model is sparse): no NaN on either side, same value."""
    A = np.kron(efe.overlap_matrix(10, 8), efe.overlap_matrix(10, 8))
    s = np.zeros(100)
    s[[44, 45, 54]] = [0.7, 0.2, 0.1]
    C_raw = np.log((np.arange(64) == 3 * 8 + 3) + efe.EPS)  # pymdp's input: raw log-preferences
    G, _, _ = efe.efe(A, s, efe.preference_log(3 * 8 + 3, 64))  # ours, own convention
    assert np.isfinite(G)
    np.testing.assert_allclose(G, pymdp_G(A, [s], C_raw), rtol=1e-6)
    G_m, _, _ = efe.efe(A, s, efe.preference_log(3 * 8 + 3, 64), eps_ambiguity=np.exp(-16))
    np.testing.assert_allclose(G_m, pymdp_G(A, [s], C_raw), rtol=1e-12)


def _paths():
    out = [pytest.param(peg_path(0.3), id="synthetic_peg")]
    try:
        import agile_tasks
        from agile_core.cell import default_T_world_part
        from agile_core.errors import AgileError
        from agile_core.plugins import PluginHost
        from agile_core.registry import Registry
    except ImportError:
        return out
    host = PluginHost(entry_points=False)
    host.add(agile_tasks, "tasks")
    for name, task in sorted(Registry.build(host).tasks.items()):
        try:
            out.append(pytest.param(task.nominal_path().transformed(default_T_world_part()), id=name))
        except AgileError:
            continue  # not trained yet
    return out


def _oracle_B(shift: int, sigma_cells: float, n: int) -> np.ndarray:
    """(n, n) 1-D transition written from scipy.stats: column i is N(i + shift, σ²) over the cells, edges absorb."""
    edges = np.arange(1, n) - 0.5  # interior cell edges relative to a unit source at cell 0's centre
    B = np.empty((n, n))
    for i in range(n):
        cdf = norm.cdf(edges, loc=i + shift, scale=sigma_cells)
        B[:, i] = np.diff(np.concatenate([[0.0], cdf, [1.0]]))
    return B


def _oracle_A(n: int, m: int) -> np.ndarray:
    """(m, n) overlap of n state cells with m observation cells over the same interval."""
    A = np.zeros((m, n))
    for i in range(n):
        lo, hi = i / n, (i + 1) / n
        for o in range(m):
            A[o, i] = max(0.0, min(hi, (o + 1) / m) - max(lo, o / m)) * n
    return A


@pytest.mark.parametrize("nominal", _paths())
@pytest.mark.parametrize("robot", [0, 2])
def test_default_mode_window_against_an_independent_oracle(nominal, robot):
    """The default evaluator (paper mode, constant noise, task grid, distance preference) on the longest window
    of a real path, against a model built here from scipy.stats (B, D), dense kron'd 2-D grids, pymdp's softmax
    for eq. 7-8's σ(½ ln ·), pymdp's get_expected_states / get_expected_obs / calc_expected_utility /
    calc_states_info_gain for G. Only the window geometry (cells of the nominal path) comes from our code."""
    cands = paper_candidates(len(nominal))
    ev = AifEvaluator()  # the defaults
    assert (ev.mode, ev.noise) == ("paper", "constant")
    ctx = EvaluationContext(task="t", clearance_m=2e-4)
    d = ev.details(nominal, cands, context=ctx)
    grid = ev.last_grid
    win = ev.windows(nominal.positions_m, grid)
    w = int(np.argmax(win.length))
    L = int(win.length[w])
    n, m, c = grid.state_cells, grid.obs_cells, grid.cell_size_m
    lam = ev.preference_cost_nats
    sigma = np.sqrt((cands[robot].dx_m[0] / c) ** 2 + 1.0 / 12.0)  # Δx in cells plus one cell's quantization
    steps = np.flatnonzero(win.window_of == w)
    A1 = _oracle_A(n, m)
    A = np.kron(A1, A1)  # index v * n + u
    for p, (du, dv) in enumerate([(1, 2), (0, 2)]):
        start = win.cell_start[:, w]
        # eq. 7: D a Gaussian round the (nominal) start cell, o_1 its observation cell
        D = np.kron(_oracle_B(0, sigma, n)[:, start[dv]], _oracle_B(0, sigma, n)[:, start[du]])
        o1 = np.zeros(m * m)
        rel = win.coords_m[win.start[w]] - win.lo_m[:, w]
        ob = np.floor(rel / (c * n / m)).astype(int)
        o1[ob[dv] * m + ob[du]] = 1.0
        s1 = maths.softmax(0.5 * (np.log(D + 1e-300) + np.log(A.T @ o1 + 1e-300)))
        np.testing.assert_allclose(d.belief[robot, p, w, 0].ravel(), s1, atol=1e-10)
        # eq. 8, constant noise: each step blurs s_1 carried along the nominal shift from the window start
        qs = []
        for t in steps:
            tot = win.cell_to[:, t] - start
            Bt = np.kron(_oracle_B(int(tot[dv]), sigma, n), _oracle_B(int(tot[du]), sigma, n))
            pred = control.get_expected_states(utils.to_obj_array(s1), obj(Bt[:, :, None]), np.zeros((1, 1)))[0][0]
            qs.append(maths.softmax(0.5 * np.log(pred + 1e-300)))
        ours = d.belief[robot, p, w, 1 : L + 1].reshape(L, n * n)
        # √ of an edge cell's ~1e-17 tail (1 − Φ rounding on either side) is ~3e-9: compare at 1e-8
        np.testing.assert_allclose(np.stack(qs), ours, atol=1e-8)
        # G with C ∝ exp(−λ (|Δu| + |Δv|)) round each step's nominal observation cell, as raw log-preferences
        o = np.arange(m)
        C_raw = np.stack([-lam * (np.abs(o - win.obs_to[dv, t])[:, None] + np.abs(o - win.obs_to[du, t])[None, :]).ravel()
                          for t in steps], axis=1)
        # pymdp's calc_expected_utility floors softmax(C) at 1e-16 (e^-36.8), which a cost of λ = 16 nats per cell
        # reaches 3 cells out: the utility is taken with scipy's exact log_softmax, the info gain from pymdp.
        qo = control.get_expected_obs([utils.to_obj_array(q) for q in qs], utils.to_obj_array(A))
        utility = sum(float(q[0] @ log_softmax(C_raw[:, k])) for k, q in enumerate(qo))
        G_pymdp = -(utility + control.calc_states_info_gain(utils.to_obj_array(A), [utils.to_obj_array(q) for q in qs]))
        np.testing.assert_allclose(d.G[robot, p, w, :L].sum(), G_pymdp, rtol=1e-6)


@pytest.mark.parametrize("nominal", _paths())
@pytest.mark.parametrize("noise", ["accumulating", "constant"])
@pytest.mark.parametrize("robot", [0, 2])
def test_real_window_rollout_and_G_against_pymdp(nominal, noise, robot):
    """The paper's fixed grid (cell_size_m=0.16 mm, one-hot C), exact mode: pymdp rolls our B forward."""
    cands = paper_candidates(len(nominal))
    ev = AifEvaluator(mode="exact", noise=noise, cell_size_m=1.6e-4, preference_cost_nats=None)
    d = ev.details(nominal, cands)
    grid = ev.last_grid
    win = ev.windows(nominal.positions_m, grid)
    w = int(np.argmax(win.length))  # the longest window
    L = int(win.length[w])
    n, m = grid.state_cells, grid.obs_cells
    dims = [(1, 2), (0, 2)]
    dx_c = cands[robot].dx_m[0] / grid.cell_size_m
    steps = np.flatnonzero(win.window_of == w)

    def B(du, dv, kind, t):
        ref = win.cell_from[:, t] if kind == "step" else win.cell_start[:, w]  # constant: from the window start
        return np.kron(
            efe.transition_matrices(np.array(win.cell_to[dv, t] - ref[dv]), np.array(dx_c), n),
            efe.transition_matrices(np.array(win.cell_to[du, t] - ref[du]), np.array(dx_c), n),
        )

    for p in range(2):
        du, dv = dims[p]
        s1 = d.belief[robot, p, w, 0].ravel()
        ours = d.belief[robot, p, w, 1 : L + 1].reshape(L, n * n)
        if noise == "accumulating":  # one pymdp action per step
            Bs = np.stack([B(du, dv, "step", t) for t in steps], axis=-1)  # (100, 100, L)
            np.testing.assert_allclose(Bs.sum(axis=0), 1.0, rtol=1e-13)
            qs_pi = control.get_expected_states(utils.to_obj_array(s1), utils.to_obj_array(Bs), np.arange(L)[:, None])
            theirs = np.stack([q[0] for q in qs_pi])
        else:  # each step: one prediction from s_1 under the total shift
            theirs = np.stack(
                [
                    control.get_expected_states(utils.to_obj_array(s1), obj(B(du, dv, "total", t)[:, :, None]), np.zeros((1, 1)))[0][0]
                    for t in steps
                ]
            )
        np.testing.assert_allclose(theirs, ours, atol=1e-13)

        # G: the window's preferred observations as a time-varying raw C (n_obs, L), as a pymdp user writes it
        A = np.kron(efe.overlap_matrix(n, m), efe.overlap_matrix(n, m))
        C_raw = np.stack(
            [np.log((np.arange(m * m) == win.obs_to[dv, t] * m + win.obs_to[du, t]) + efe.EPS) for t in steps], axis=1
        )
        G_pymdp = pymdp_G(A, list(theirs), C_raw)
        G_ours = d.G[robot, p, w, :L].sum()
        np.testing.assert_allclose(G_ours, G_pymdp, rtol=1e-6)  # our convention: ln(A + 1e-16), all states
        # mirroring pymdp's constants (ln(A + e^-16), states below e^-16 skipped in the info gain): 1e-10
        G_mirror = 0.0
        for k in range(L):
            sk = ours[k]
            q = A @ sk
            keep = sk > np.exp(-16)
            h = -(A * np.log(A + np.exp(-16))).sum(axis=0)
            q_keep = A[:, keep] @ sk[keep]
            lnC = np.log(maths.softmax(C_raw[:, k]) + 1e-16)
            G_mirror += q @ (np.log(q + 1e-16) - lnC) + h[keep] @ sk[keep] + (q_keep @ np.log(q_keep + 1e-16) - q @ np.log(q + 1e-16))
        np.testing.assert_allclose(G_mirror, G_pymdp, rtol=1e-10)
        # our engine equals our dense reference
        G_dense = sum(efe.efe(A, ours[k], efe.preference_log_grid(win.obs_to[du, t], win.obs_to[dv, t], m))[0] for k, t in enumerate(steps))
        np.testing.assert_allclose(G_ours, G_dense, rtol=1e-11)

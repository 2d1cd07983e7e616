"""The EFE math: hand-computed eq. 7/8 cases, A/B properties, the batched engine against the dense reference."""

from __future__ import annotations

import numpy as np
import pytest

from agile_aif import efe

# -- eq. 7 and eq. 8 by hand ---------------------------------------------------
D2 = np.array([0.8, 0.2])
A2 = np.array([[0.9, 0.3], [0.1, 0.7]])  # (obs, state), columns sum to 1
B2 = np.array([[0.7, 0.2], [0.3, 0.8]])


def test_eq7_two_states_by_hand():
    o = np.array([1.0, 0.0])
    # D ⊙ Aᵀo = [0.72, 0.06]; σ(½ ln x) = √x / Σ√x
    expected = np.array([np.sqrt(0.72), np.sqrt(0.06)]) / (np.sqrt(0.72) + np.sqrt(0.06))
    np.testing.assert_allclose(efe.paper_initial_state(D2, A2, o), expected, rtol=1e-14)
    np.testing.assert_allclose(expected, [0.775990, 0.224010], atol=1e-6)
    np.testing.assert_allclose(efe.exact_initial_state(D2, A2, o), [0.72 / 0.78, 0.06 / 0.78], rtol=1e-14)


def test_eq8_two_states_by_hand():
    s = np.array([0.5, 0.5])
    # B s = [0.45, 0.55]
    np.testing.assert_allclose(efe.exact_step(B2, s), [0.45, 0.55], rtol=1e-14)
    np.testing.assert_allclose(efe.paper_step(B2, s), [0.474937, 0.525063], atol=1e-6)
    np.testing.assert_allclose(
        efe.paper_step(B2, s), np.sqrt([0.45, 0.55]) / np.sqrt([0.45, 0.55]).sum(), rtol=1e-14
    )


def test_eq7_eq8_on_a_2x2_grid_by_hand():
    """Four states (2 × 2 grid, index i_v * 2 + i_u): the grid model is the product of its axes."""
    Du, Dv = np.array([0.8, 0.2]), np.array([0.6, 0.4])
    A = np.kron(A2, A2)
    D = np.kron(Dv, Du)  # [0.48, 0.12, 0.32, 0.08]
    o = np.array([1.0, 0, 0, 0])  # observation (0, 0)
    # D ⊙ Aᵀo = D ⊙ kron([0.9, 0.3], [0.9, 0.3]) = [0.3888, 0.0324, 0.0864, 0.0072]
    prod = np.array([0.3888, 0.0324, 0.0864, 0.0072])
    np.testing.assert_allclose(D * (o @ A), prod, rtol=1e-12)
    np.testing.assert_allclose(efe.paper_initial_state(D, A, o), np.sqrt(prod) / np.sqrt(prod).sum(), rtol=1e-12)
    s1 = efe.paper_initial_state(D, A, o)
    # ... and it factorizes: √(a ⊗ b) normalized = normalized √a ⊗ normalized √b
    su = efe.paper_initial_state(Du, A2, np.array([1.0, 0]))
    sv = efe.paper_initial_state(Dv, A2, np.array([1.0, 0]))
    np.testing.assert_allclose(s1, np.kron(sv, su), rtol=1e-12)
    B = np.kron(B2, B2)
    s2 = efe.paper_step(B, np.full(4, 0.25))
    # B s for the uniform state: kron([0.45, 0.55], [0.45, 0.55]) = [0.2025, 0.2475, 0.2475, 0.3025]
    bs = np.array([0.2025, 0.2475, 0.2475, 0.3025])
    np.testing.assert_allclose(efe.exact_step(B, np.full(4, 0.25)), bs, rtol=1e-12)
    np.testing.assert_allclose(s2, np.sqrt(bs) / np.sqrt(bs).sum(), rtol=1e-12)


def test_efe_two_states_by_hand():
    s = np.array([0.25, 0.75])
    q = A2 @ s  # [0.45, 0.55]
    ln_C = np.log([0.9, 0.1])
    h = -(A2 * np.log(A2)).sum(axis=0)
    G, r, amb = efe.efe(A2, s, ln_C)
    np.testing.assert_allclose(q, [0.45, 0.55])
    np.testing.assert_allclose(r, 0.45 * np.log(0.45 / 0.9) + 0.55 * np.log(0.55 / 0.1), rtol=1e-12)
    np.testing.assert_allclose(amb, h @ s, rtol=1e-12)
    np.testing.assert_allclose(G, r + amb)


# -- A, B, D ----------------------------------------------------------------------
@pytest.mark.parametrize("n_state,n_obs", [(10, 8), (10, 7), (10, 10), (2, 1), (7, 3)])
def test_overlap_columns_sum_to_one(n_state, n_obs):
    A = efe.overlap_matrix(n_state, n_obs)
    assert A.shape == (n_obs, n_state)
    np.testing.assert_allclose(A.sum(axis=0), 1.0, rtol=1e-14)
    assert (A >= 0).all()


def test_overlap_values_10_to_8():
    A = efe.overlap_matrix(10, 8)  # state cells 0.1 wide, observation cells 0.125 wide
    np.testing.assert_allclose(A[:2, :3], [[1.0, 0.25, 0.0], [0.0, 0.75, 0.5]], atol=1e-12)
    np.testing.assert_allclose(efe.overlap_matrix(10, 10), np.eye(10), atol=1e-12)


@pytest.mark.parametrize("sigma", [0.0, 0.3, 0.75, 1.0, 1.875, 6.0])
def test_transition_columns_sum_to_one(sigma):
    shifts = np.arange(-9, 10)
    B = efe.transition_matrices(shifts, np.full(len(shifts), sigma), 10)  # (19, 10, 10)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, rtol=1e-13)
    assert (B >= 0).all()


def test_transition_zero_width_is_a_shift_with_absorbing_edges():
    B = efe.transition_matrices(np.array(2), np.array(0.0), 5)
    expected = np.zeros((5, 5))
    for i in range(5):
        expected[min(i + 2, 4), i] = 1.0
    np.testing.assert_allclose(B, expected, atol=1e-15)


def test_transition_is_a_discrete_gaussian_away_from_the_edges():
    from scipy.stats import norm

    B = efe.transition_matrices(np.array(1), np.array(0.8), 21)
    col = B[:, 10]  # source cell 10 moves to 11 and spreads
    m = np.arange(21) - 11
    np.testing.assert_allclose(col[3:19], (norm.cdf((m + 0.5) / 0.8) - norm.cdf((m - 0.5) / 0.8))[3:19], atol=1e-15)


def test_table_apply_matches_materialized_B():
    rng = np.random.default_rng(1)
    n, P = 10, 300
    v = rng.random((n, P))
    shift = rng.integers(-9, 10, P)
    for sig in (np.full(P, 0.9), rng.choice([0.2, 0.9, 2.5], P), rng.uniform(0.1, 3, P)):
        table = efe.TransitionTable(sig, n)
        got = table.apply(v, shift, table.group)
        B = efe.transition_matrices(shift, sig, n)  # (P, n, n)
        np.testing.assert_allclose(got, np.einsum("pji,ip->jp", B, v), atol=1e-14)
        H = table.edge_cdf(v, table.group)  # every shift at once
        for k in (-3, 0, 4):
            F = H[np.arange(1, n) - k + (n - 2)]
            Bk = efe.transition_matrices(np.full(P, k), sig, n)
            np.testing.assert_allclose(efe.cells_from_cdf(F, v.sum(axis=0)), np.einsum("pji,ip->jp", Bk, v), atol=1e-14)


def test_safe_log_never_infinite():
    assert np.isfinite(efe.safe_log(np.array([0.0, -1e-300, 1e-320]))).all()
    A = np.array([[1.0, 0.0], [0.0, 1.0]])
    G, r, amb = efe.efe(A, np.array([1.0, 0.0]), np.log(np.array([1.0, 0.0]) + efe.EPS))
    assert np.isfinite([G, r, amb]).all()
    np.testing.assert_allclose([r, amb], [0.0, 0.0], atol=1e-14)  # 0 ln 0 = 0


def test_preference_log_convention():
    lnC = efe.preference_log(np.array([0, 3]), 8)
    C = np.exp(lnC)
    np.testing.assert_allclose(C.sum(axis=-1), 1.0, rtol=1e-14)  # normalized (up to the EPS floor)
    assert lnC[1, 3] == pytest.approx(0.0, abs=1e-14)
    assert lnC[1, 0] == pytest.approx(np.log(2 * efe.EPS), rel=1e-12)  # softmax gives EPS, the log adds EPS
    hit, miss = efe.preference_hit_miss(8)
    np.testing.assert_allclose([lnC[1, 3], lnC[1, 0]], [hit, miss], rtol=1e-14, atol=1e-15)
    grid = efe.preference_log_grid(2, 5, 8)  # one-hot on (o_u=2, o_v=5) over 64 cells
    assert grid.shape == (64,) and grid.argmax() == 5 * 8 + 2


# -- the batched engine against the dense reference --------------------------------------
def _dense_window(mode, noise, sig_u, sig_v, start, obs0, shifts_u, shifts_v, n=10, m=8):
    """The grid model written densely: 100 states, kron'd A, B, D, C."""
    Au = efe.overlap_matrix(n, m)
    A = np.kron(Au, Au)
    Du = efe.transition_matrices(np.array(0), np.array(sig_u[0]), n)[:, start[0]]
    Dv = efe.transition_matrices(np.array(0), np.array(sig_v[0]), n)[:, start[1]]
    o = np.zeros(m * m)
    o[obs0[1] * m + obs0[0]] = 1.0
    init = efe.paper_initial_state if mode == "paper" else efe.exact_initial_state
    step = efe.paper_step if mode == "paper" else efe.exact_step
    s1 = init(np.kron(Dv, Du), A, o)
    states, s = [], s1
    cum_u = np.concatenate([[0], np.cumsum(shifts_u)])
    cum_v = np.concatenate([[0], np.cumsum(shifts_v)])
    for t in range(len(shifts_u)):
        if noise == "accumulating":
            B = np.kron(
                efe.transition_matrices(np.array(shifts_v[t]), np.array(sig_v[t + 1]), n),
                efe.transition_matrices(np.array(shifts_u[t]), np.array(sig_u[t + 1]), n),
            )
            s = step(B, s)
        else:  # one blur of s_1 under the total shift from the window start
            B = np.kron(
                efe.transition_matrices(np.array(cum_v[t + 1]), np.array(sig_v[t + 1]), n),
                efe.transition_matrices(np.array(cum_u[t + 1]), np.array(sig_u[t + 1]), n),
            )
            s = step(B, s1)
        states.append(s)
    return A, s1, np.array(states)


@pytest.mark.parametrize("mode", efe.MODES)
@pytest.mark.parametrize("noise", efe.NOISES)
def test_engine_equals_dense_grid_model(mode, noise):
    n, m = 10, 8
    rng = np.random.default_rng(7)
    L = 5
    shifts = rng.integers(-1, 2, (2, L))
    start = (4, 5)
    obs0 = (3, 4)
    sig = np.array([0.75, 1.4])  # per axis, constant (static model)
    sig_u, sig_v = np.full(L + 1, sig[0]), np.full(L + 1, sig[1])
    A, s1_dense, s_dense = _dense_window(mode, noise, sig_u, sig_v, start, obs0, shifts[0], shifts[1], n, m)

    Au = efe.overlap_matrix(n, m)
    cum = np.concatenate([np.zeros((2, 1), int), np.cumsum(shifts, axis=1)[:, :-1]], axis=1)
    s1, s = efe.rollout(
        np.array([[start[0]], [start[1]]]),
        np.array([[obs0[0]], [obs0[1]]]),
        sig[:, None],
        np.zeros(L, dtype=int),
        np.arange(L),
        shifts,
        cum,
        np.repeat(sig[:, None], L, axis=1),
        Au,
        mode=mode,
        noise=noise,
    )
    np.testing.assert_allclose(np.kron(s1[:, 1, 0], s1[:, 0, 0]), s1_dense, atol=1e-13)
    for t in range(L):
        np.testing.assert_allclose(np.kron(s[:, 1, t], s[:, 0, t]), s_dense[t], atol=1e-13)

    # risk + ambiguity: the per-axis sums equal the grid values with C = c_u ⊗ c_v
    obs_nom = rng.integers(0, m, (2, L))
    ne, hit, amb_ax, dist = efe.step_efe(s, Au, obs_nom)
    parts = [(ne[k], hit[k], amb_ax[k], dist[k]) for k in (0, 1)]
    risk, amb = efe.plane_efe(parts[0], parts[1], m)
    for t in range(L):
        G, r, a = efe.efe(A, s_dense[t], efe.preference_log_grid(obs_nom[0, t], obs_nom[1, t], m))
        np.testing.assert_allclose(risk[t], r, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(amb[t], a, rtol=1e-11, atol=1e-12)
    # the finite distance cost (the default C): the factorized risk equals the dense KL with C = c_u ⊗ c_v
    for lam in (4.0, 16.0):
        risk_d, _ = efe.plane_efe(parts[0], parts[1], m, lam, obs_nom[0], obs_nom[1])
        for t in range(L):
            ln_C = efe.distance_preference_log(obs_nom[0, t], obs_nom[1, t], m, lam)
            np.testing.assert_allclose(np.exp(ln_C).sum(), 1.0, rtol=1e-12)
            q = efe.expected_obs(A, s_dense[t])
            np.testing.assert_allclose(risk_d[t], (q * (efe.safe_log(q) - ln_C)).sum(), rtol=1e-10, atol=1e-10)


def test_engine_varying_width_matches_constant_width_branch():
    """Configuration model (Δx varying along the path) takes the per-step branch; same math."""
    n, m, L = 10, 8, 6
    Au = efe.overlap_matrix(n, m)
    shifts = np.array([[1, 0, 1, -1, 0, 1]])
    cum = np.concatenate([[[0]], np.cumsum(shifts, axis=1)[:, :-1]], axis=1)
    args = (np.array([[4]]), np.array([[3]]), np.array([[0.9]]), np.zeros(L, int), np.arange(L), shifts, cum)
    _, s_const = efe.rollout(*args, np.full((1, L), 0.9), Au)
    _, s_var = efe.rollout(*args, np.full((1, L), 0.9) + np.r_[0, 0, 0, 0, 0, 1e-300], Au)  # same values
    np.testing.assert_allclose(s_var, s_const, atol=1e-15)
    wide = np.linspace(0.5, 2.0, L)[None]
    _, s_w = efe.rollout(*args, wide, Au)
    for t in range(L):
        B = efe.transition_matrices(np.array(cum[0, t] + shifts[0, t]), np.array(wide[0, t]), n)
        s1, _ = efe.rollout(*args, wide, Au)
        ref = np.sqrt(B @ s1[:, 0, 0])
        # √ turns the ~1e-16 rounding of a 1e-13 tail mass into ~1e-10: compare at 1e-9.
        np.testing.assert_allclose(s_w[:, 0, t], ref / ref.sum(), atol=1e-9)

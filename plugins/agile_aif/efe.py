"""Expected free energy on a discretization window (paper eqs. 7-9), pure math, no I/O.

Two layers:

* a dense reference on one grid (``expected_obs``, ``risk``, ``ambiguity_vector``,
  ``paper_initial_state`` ...) written exactly as the equations, used by the
  tests, the pymdp oracle and the recordings;
* the batched engine (``rollout``, ``step_efe``, ``plane_efe``) that the
  evaluator runs. Every matrix of the model factorizes over the two axes of a
  projection plane (``A = A_u ⊗ A_v``, ``B = B_u ⊗ B_v``, ``D = D_u ⊗ D_v``)
  and so does the state: the engine works on 10-cell 1-D marginals instead of
  100-cell grids, and the blur is a 1-D Gaussian convolution. Entropies and
  ambiguities of a product add up, and the probability of hitting the
  preferred observation cell multiplies, which gives the plane's risk and
  ambiguity exactly (tested against the dense reference).

Epsilon convention (the only one): every logarithm is ``ln(max(x, 0) + EPS)``
with ``EPS = 1e-16`` (pymdp's constant), so ``0 ln 0 = 0`` and nothing is ever
``-inf``. The preferred observation ``C`` of a plane is noiseless:
``C = softmax(ln(onehot + EPS))`` on the nominal observation cell, logged like
everything else (this is also exactly what pymdp does to such a C), so each
unit of predicted probability outside the preferred cell costs about
``ln(1/(2 EPS)) = 36.0`` nats of risk. The paper's ``σ(½ ln x)`` is evaluated as
``√x / Σ√x`` (exact, no log needed). A Gaussian width of zero is floored at
``SIGMA_FLOOR_CELLS`` so a robot with zero Δx gets an exact shift.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from scipy.special import ndtr, xlogy

EPS = 1e-16
SIGMA_FLOOR_CELLS = 1e-9
MODES = ("paper", "exact")
NOISES = ("constant", "accumulating")


def safe_log(x: np.ndarray) -> np.ndarray:
    """``ln(max(x, 0) + EPS)``: the one log used everywhere."""
    return np.log(np.maximum(x, 0.0) + EPS)


def normalize(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Divide by the sum along ``axis`` (the callers guarantee a positive sum)."""
    return x / x.sum(axis=axis, keepdims=True)


# --------------------------------------------------------------------------
# Dense reference (one grid, written as the paper writes it)
# --------------------------------------------------------------------------


def expected_obs(A: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``q = A s``: (n_obs, n_state) @ (..., n_state) -> (..., n_obs)."""
    return s @ A.T


def ambiguity_vector(A: np.ndarray, eps: float = EPS) -> np.ndarray:
    """``h_s = -Σ_o A_os ln A_os`` (n_state,): the entropy of each state's observation."""
    return -(A * np.log(np.maximum(A, 0.0) + eps)).sum(axis=0)


def risk(q: np.ndarray, ln_C: np.ndarray, eps: float = EPS) -> np.ndarray:
    """``q · (ln q - ln C)``: KL of predicted from preferred observations, (..., n_obs) -> (...)."""
    return (q * (np.log(np.maximum(q, 0.0) + eps) - ln_C)).sum(axis=-1)


def efe(A: np.ndarray, s: np.ndarray, ln_C: np.ndarray, eps: float = EPS, eps_ambiguity: float | None = None):
    """Eq. 9 as intended for one step: ``G = q·(ln q − ln C) + h·s``.

    Returns ``(G, risk, ambiguity)``, each of shape ``s.shape[:-1]``.
    ``eps_ambiguity`` defaults to ``eps`` (pymdp uses ``exp(-16)`` there).
    """
    q = expected_obs(A, s)
    r = risk(q, ln_C, eps)
    amb = s @ ambiguity_vector(A, eps if eps_ambiguity is None else eps_ambiguity)
    return r + amb, r, amb


def log_softmax(c: np.ndarray) -> np.ndarray:
    """Normalized log-preferences ``c - logsumexp(c)`` along the last axis."""
    m = c.max(axis=-1, keepdims=True)
    return c - m - np.log(np.exp(c - m).sum(axis=-1, keepdims=True))


def preference_log(obs_index, n_obs: int) -> np.ndarray:
    """``ln C`` of a noiseless preferred observation: ``C = softmax(ln(onehot + EPS))``, logged as ``ln(C + EPS)``.

    (...,) int -> (..., n_obs). This is exactly what pymdp does to a raw
    log-preference ``ln(onehot + EPS)``, so both sides agree.
    """
    onehot = np.arange(n_obs) == np.asarray(obs_index)[..., None]
    return safe_log(np.exp(log_softmax(np.log(onehot + EPS))))


def preference_log_grid(obs_u, obs_v, n_obs: int) -> np.ndarray:
    """``ln C`` over a plane's observation grid (n_obs² cells, index o_v * n_obs + o_u), one-hot on (o_u, o_v)."""
    return preference_log(np.asarray(obs_v) * n_obs + np.asarray(obs_u), n_obs * n_obs)


def preference_hit_miss(n_cells: int, cost_nats: float | None = None) -> tuple[float, float]:
    """``(ln C_hit, ln C_miss)`` over ``n_cells`` observation cells.

    ``cost_nats=None``: :func:`preference_log`'s one-hot C with the EPS floor (the paper's noiseless C; leaving
    costs ≈ 36.8 nats). A finite ``cost_nats`` λ: ``C = softmax(−λ · [o ≠ nominal])``, exactly
    ``ln C_miss = ln C_hit − λ`` (no floor).
    """
    if cost_nats is None:
        z = 1.0 + n_cells * EPS
        return float(np.log((1.0 + EPS) / z + EPS)), float(np.log(EPS / z + EPS))
    ln_hit = -float(np.log1p((n_cells - 1) * np.exp(-cost_nats)))
    return ln_hit, ln_hit - float(cost_nats)


def paper_initial_state(D: np.ndarray, A: np.ndarray, o: np.ndarray) -> np.ndarray:
    """Eq. 7: ``s_1 = σ(½(ln D + ln Aᵀo))`` = normalized ``√(D ⊙ Aᵀo)``."""
    return normalize(np.sqrt(np.maximum(D * (o @ A), 0.0)))


def exact_initial_state(D: np.ndarray, A: np.ndarray, o: np.ndarray) -> np.ndarray:
    """Bayes' rule without the ½: ``s_1 ∝ D ⊙ Aᵀo``."""
    return normalize(np.maximum(D * (o @ A), 0.0))


def paper_step(B: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Eq. 8: ``s_τ = σ(½ ln(B s_τ-1))`` = normalized ``√(B s)``."""
    return normalize(np.sqrt(np.maximum(s @ B.T, 0.0)))


def exact_step(B: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The exact prediction ``s_τ = B s_τ-1``."""
    return s @ B.T


# --------------------------------------------------------------------------
# 1-D factors of the window model
# --------------------------------------------------------------------------


def overlap_matrix(n_state: int, n_obs: int) -> np.ndarray:
    """``A`` of one axis (n_obs, n_state): the fraction of each state cell inside each observation cell.

    Both grids cover the same interval; columns sum to 1.
    """
    s_edges = np.arange(n_state + 1) / n_state
    o_edges = np.arange(n_obs + 1) / n_obs
    lo = np.maximum(o_edges[:-1, None], s_edges[None, :-1])
    hi = np.minimum(o_edges[1:, None], s_edges[None, 1:])
    A = np.clip(hi - lo, 0.0, None) * n_state
    return A / A.sum(axis=0, keepdims=True)


def transition_matrices(shift_cells: np.ndarray, sigma_cells: np.ndarray, n: int) -> np.ndarray:
    """``B`` of one axis, materialized: (...,) int shift, (...,) width in cells -> (..., n, n).

    Column i is a Gaussian of width ``sigma`` centred on cell ``i + shift``
    (the nominal move from the cell of p_τ to the cell of p_τ+1), integrated
    over the cells; the two edge cells absorb the tails, so every column sums
    to 1 and mass that would leave the window stays on its border.
    """
    shift = np.asarray(shift_cells)[..., None, None]
    sigma = np.maximum(np.asarray(sigma_cells, dtype=float), SIGMA_FLOOR_CELLS)[..., None, None]
    j = np.arange(1, n)[:, None]  # interior cell edges (edge j lies between cells j-1 and j)
    i = np.arange(n)[None, :]
    cdf = ndtr((j - i - shift - 0.5) / sigma)  # (..., n-1, n): P(x < edge j) for source i
    shape = cdf.shape[:-2] + (1, n)
    cdf = np.concatenate([np.zeros(shape), cdf, np.ones(shape)], axis=-2)
    return np.diff(cdf, axis=-2)


_TABLES: "OrderedDict[tuple, tuple]" = OrderedDict()  # widths -> (cdfT, edgeT, memo), most recent last
_TABLES_MAX = 32


def _remember(key: tuple, table: "TransitionTable") -> None:
    _TABLES[key] = (table._cdfT, table._edgeT, table.memo)
    while len(_TABLES) > _TABLES_MAX:
        _TABLES.popitem(last=False)


class TransitionTable:
    """Applies many 1-D ``B`` matrices without building them (cells-first layout: states are (n, P)).

    ``B`` depends on the step only through the integer shift and the width; for
    each distinct width the cumulative Gaussian at every half-integer offset is
    tabulated once (a few dozen ``ndtr`` calls). A batch of states is shifted
    onto an extended axis and multiplied by one small Toeplitz matrix per
    width. Under the static model there is one width per robot and the
    columns of one robot are contiguous, so each width is one BLAS call on a
    view. Cells come first so every elementwise operation runs along the long
    batch axis.
    """

    def __init__(self, sigma_cells: np.ndarray, n: int):
        sigma = np.maximum(np.asarray(sigma_cells, dtype=float).ravel(), SIGMA_FLOOR_CELLS)
        self.n = n
        self.values, self.group = np.unique(sigma, return_inverse=True)
        # The tables depend only on the widths: reuse them across calls (same robots, same path or not).
        self._key = (n, self.values.tobytes())
        cached = _TABLES.get(self._key)
        self._cdfT, self._edgeT, self.memo = cached if cached else (None, None, {})
        if cached is None:
            _remember(self._key, self)

    def _store(self) -> None:
        if self._key in _TABLES:
            _TABLES[self._key] = (self._cdfT, self._edgeT, self.memo)

    @property
    def cdfT(self) -> np.ndarray:
        """(G, n-1, 3n-2): mass below interior edge j of a unit source at shifted position x."""
        if self._cdfT is None:
            n = self.n
            x = np.arange(-(n - 1), 2 * n - 1)  # shifted source positions, index x + n - 1
            j = np.arange(1, n)
            self._cdfT = ndtr((j[:, None] - x[None, :] - 0.5)[None] / self.values[:, None, None])
            self._store()
        return self._cdfT

    @property
    def edgeT(self) -> np.ndarray:
        """(G, 3n-3, n): mass below every shifted edge e = j - k in [2-n, 2n-2] of a unit source at cell i."""
        if self._edgeT is None:
            n = self.n
            e = np.arange(2 - n, 2 * n - 1)
            i = np.arange(n)
            self._edgeT = ndtr((e[:, None] - i[None, :] - 0.5)[None] / self.values[:, None, None])
            self._store()
        return self._edgeT

    def column(self, cell: np.ndarray, group: np.ndarray) -> np.ndarray:
        """Column ``cell`` of the unshifted ``B`` (a Gaussian round that cell): (P,), (P,) -> (n, P)."""
        n = self.n
        F = self.edgeT[group[None, :], (np.arange(1, n) + (n - 2))[:, None], cell[None, :]]  # (n-1, P)
        return cells_from_cdf(F, 1.0)

    def _grouped(self, tab: np.ndarray, v: np.ndarray, group: np.ndarray, out: np.ndarray) -> None:
        """out[:, p] = tab[group[p]] @ v[:, p] for (G, a, b) tab, (b, P) v, (a, P) out."""
        P = v.shape[1]
        if len(self.values) == 1:
            np.matmul(tab[0], v, out=out)
            return
        cut = np.flatnonzero(group[1:] != group[:-1]) + 1
        if len(cut) < 4 * len(self.values):  # contiguous runs (static model)
            edges = np.concatenate([[0], cut, [P]])
            for a, b in zip(edges[:-1], edges[1:]):
                out[:, a:b] = tab[group[a]] @ v[:, a:b]
        else:
            out[:] = np.einsum("pab,bp->ap", tab[group], v)

    def apply(self, v: np.ndarray, shift: np.ndarray, group: np.ndarray) -> np.ndarray:
        """``B v`` for a batch: v (n, P), shift (P,) int in [-(n-1), n-1], group (P,) -> (n, P)."""
        n = self.n
        P = v.shape[1]
        ext = np.zeros((3 * n - 2, P))
        ext[np.arange(n)[:, None] + (shift[None, :] + (n - 1)), np.arange(P)[None, :]] = v
        F = np.empty((n - 1, P))
        self._grouped(self.cdfT, ext, group, F)
        return cells_from_cdf(F, v.sum(axis=0))

    def edge_cdf(self, v: np.ndarray, group: np.ndarray) -> np.ndarray:
        """Blurred mass of v below every shifted edge: (n, P), (P,) -> (3n-3, P).

        Row ``e + (n-2)`` holds ``Σ_i v_i Φ((e - i - ½)/σ)`` for e in
        [2-n, 2n-2]; a step with shift k then has ``P(x < edge j) = H[j - k]``,
        so the blur of one state under every shift costs one small matmul.
        """
        H = np.empty((3 * self.n - 3, v.shape[1]))
        self._grouped(self.edgeT, v, group, H)
        return H


def cells_from_cdf(F: np.ndarray, total) -> np.ndarray:
    """Cell masses from the mass below each interior edge: (n-1, ...) -> (n, ...); edges absorb the tails."""
    out = np.empty((F.shape[0] + 1,) + F.shape[1:])
    out[0] = F[0]
    np.subtract(F[1:], F[:-1], out=out[1:-1])
    np.subtract(total, F[-1], out=out[-1])
    return np.maximum(out, 0.0, out=out)


# --------------------------------------------------------------------------
# Batched window engine
# --------------------------------------------------------------------------


def rollout(
    start_cell: np.ndarray,
    start_obs: np.ndarray,
    sigma_start: np.ndarray,
    window_of: np.ndarray,
    pos_in_window: np.ndarray,
    shift: np.ndarray,
    cum_shift: np.ndarray,
    sigma_step: np.ndarray,
    A: np.ndarray,
    mode: str = "paper",
    noise: str = "constant",
    gather_index: np.ndarray | None = None,
):
    """Predicted 1-D state marginals of Q independent problems (e.g. robot × axis) over W windows and T steps.

    Window level, (Q, W): ``start_cell`` (int) state cell of the robot's
    realized start, around which D is a Gaussian of width ``sigma_start``
    cells (eq. 7's D); ``start_obs`` (int) its observation cell (eq. 7's o_1).
    Step level, steps of all windows in time order: ``window_of`` (T,) and
    ``pos_in_window`` (T,) place each step; ``shift`` (Q, T) int is the nominal
    cell shift (B's nominal part), ``cum_shift`` (Q, T) int the nominal shift
    from the window start to the step's origin, ``sigma_step`` (Q, T) the Δx
    of the step in cells (B's blur). Under the static model (one Δx per
    problem) pass ``sigma_start`` and ``sigma_step`` as (Q, 1): the fast path.
    ``gather_index`` is :func:`constant_gather_index` of the same arguments
    (robot-independent, so callers may cache it per path).

    ``noise="constant"``: every step blurs the noiseless nominal state once
    (the robot observes itself, errors do not pile up): ``s_τ = B_τ-1 s̄_τ-1``
    where ``s̄_τ-1`` is s_1 carried along the nominal shifts without noise (the
    shift is not absorbed at the window edge until the blur).
    ``"accumulating"``: ``s_τ = B_τ-1 s_τ-1``. ``mode="paper"`` applies eq.
    7/8's ``σ(½ ln ·)`` to every prediction, ``"exact"`` the plain rollout.

    Returns ``(s1, s)`` cells first: (n, Q, W) window starts, (n, Q, T) steps.
    """
    if mode not in MODES or noise not in NOISES:
        raise ValueError(f"mode {mode!r} / noise {noise!r}: choose mode from {MODES}, noise from {NOISES}")
    Q, W = start_cell.shape
    T = len(window_of)
    n = A.shape[1]
    squash = np.sqrt if mode == "paper" else (lambda x: x)
    # Static model: one width per problem row, passed as (Q, 1); the table then has one entry per row value.
    rows_only = sigma_start.shape[1] == 1 and sigma_step.shape[1] == 1
    if rows_only:
        table = TransitionTable(sigma_step[:, 0], n)
        group_start = np.repeat(table.group, W)
        group_step = np.repeat(table.group, T)
    else:
        table = TransitionTable(np.concatenate([sigma_start.ravel(), sigma_step.ravel()]), n)
        group_start = table.group[: Q * W]
        group_step = table.group[Q * W :]

    # eq. 7 for every (width, start cell, start observation) at once, then one gather (o_1 one-hot: Aᵀo = row of A)
    memo_key = ("init", mode, A.shape, A.tobytes())
    init = table.memo.get(memo_key)
    if init is None:
        D_all = cells_from_cdf(np.moveaxis(table.edgeT[:, n - 1 : 2 * n - 2, :], 1, 0), 1.0)  # (n, G, n_cells)
        init = squash(D_all.transpose(1, 2, 0)[:, :, None, :] * A[None, None, :, :])  # (G, cell, obs, n)
        total = init.sum(axis=-1, keepdims=True)  # 0 only for a cell outside its observation cell (never gathered)
        init = np.divide(init, total, out=np.zeros_like(init), where=total > 0)
        table.memo[memo_key] = init
    s1 = init[group_start, start_cell.ravel(), start_obs.ravel()].T  # (n, Q*W)

    if noise == "constant":
        if rows_only:
            # (Q, 3n-3, W): one batched product, each problem row with its own width
            H = np.matmul(table.edgeT[table.group], s1.reshape(n, Q, W).transpose(1, 0, 2))
            if gather_index is None:
                gather_index = constant_gather_index(cum_shift + shift, window_of, W, n)
            pred = cells_from_cdf(np.take(H, gather_index), 1.0)  # row j - k of each step's window start
        else:  # Δx varies along the path (configuration model): one apply per step
            total = (cum_shift + shift).ravel()  # (Q*T,) shift from the window start
            col = (np.arange(Q)[:, None] * W + window_of[None, :]).ravel()  # window-start column of each step
            pred = table.apply(s1[:, col], total, group_step)
        if mode == "paper":
            np.sqrt(pred, out=pred)
        pred /= pred.sum(axis=0)
        s = pred.reshape(n, Q, T)
    else:
        s = np.empty((n, Q, T))
        s1q = s1.reshape(n, Q, W)
        for t in range(int(pos_in_window.max()) + 1):
            sel = np.flatnonzero(pos_in_window == t)  # steps that are the t-th of their window
            prev = s1q[:, :, window_of[sel]] if t == 0 else s[:, :, sel - 1]  # a window's steps are consecutive
            k = len(sel)
            rows = (np.arange(Q)[:, None] * T + sel[None, :]).ravel()
            nxt = table.apply(prev.reshape(n, Q * k), shift.ravel()[rows], group_step[rows])
            s[:, :, sel] = normalize(squash(nxt), axis=0).reshape(n, Q, k)
    return s1.reshape(n, Q, W), s


def constant_gather_index(total_shift: np.ndarray, window_of: np.ndarray, W: int, n: int) -> np.ndarray:
    """Flat index into the (Q, 3n-3, W) blurred edge masses of the window starts, for every step's edges.

    total_shift (Q, T) int: nominal shift from the window start to the step's end -> (n-1, Q*T).
    """
    Q, T = total_shift.shape
    base = (np.arange(Q)[:, None] * ((3 * n - 3) * W) + window_of[None, :]).ravel()  # (Q*T,)
    idx = np.subtract.outer(np.arange(1, n) + (n - 2), total_shift.ravel())  # edge row j - k
    idx *= W
    idx += base
    return idx


def step_efe(states: np.ndarray, A: np.ndarray, obs_nominal: np.ndarray):
    """Per-axis parts of risk and ambiguity of 1-D marginals (cells first).

    states (n, ...) with preferred observation cells obs_nominal (...) int ->
    ``(neg_entropy, q_hit, ambiguity)`` each (...): ``Σ q ln q`` of the
    predicted observation marginal, its probability of the preferred cell,
    and ``h·s``. :func:`plane_efe` combines two axes into a plane's values.
    """
    n = states.shape[0]
    batch = states.shape[1:]
    S = states.reshape(n, -1)
    q = A @ S  # (n_obs, P), >= 0 since A and S are
    lq = q + EPS
    np.log(lq, out=lq)
    lq *= q
    neg_entropy = lq.sum(axis=0)
    o_nom = np.asarray(obs_nominal).ravel()
    q_hit = q[o_nom, np.arange(S.shape[1])]
    amb = ambiguity_vector(A) @ S
    dist = np.abs(np.arange(q.shape[0])[:, None] - o_nom[None, :])  # (n_obs, P) cells from the preferred one
    exp_dist = (q * dist).sum(axis=0)
    return neg_entropy.reshape(batch), q_hit.reshape(batch), amb.reshape(batch), exp_dist.reshape(batch)


def distance_preference_log_norm(obs_nominal: np.ndarray, n_obs: int, cost_nats: float) -> np.ndarray:
    """``ln Z = ln Σ_o exp(−λ |o − o_nom|)`` of a 1-D preference ``C_o ∝ exp(−λ |o − o_nom|)``, (...) -> (...)."""
    o = np.arange(n_obs)
    d = np.abs(o - np.asarray(obs_nominal)[..., None])
    return np.log(np.exp(-cost_nats * d).sum(axis=-1))


def distance_preference_log(obs_u, obs_v, n_obs: int, cost_nats: float) -> np.ndarray:
    """Dense ``ln C`` over a plane's grid (index o_v * n_obs + o_u): ``C ∝ exp(−λ (|Δu| + |Δv|))`` (for tests)."""
    o = np.arange(n_obs)
    lu = -cost_nats * np.abs(o - obs_u) - distance_preference_log_norm(np.asarray(obs_u), n_obs, cost_nats)
    lv = -cost_nats * np.abs(o - obs_v) - distance_preference_log_norm(np.asarray(obs_v), n_obs, cost_nats)
    return (lv[:, None] + lu[None, :]).ravel()


def plane_efe(parts_u, parts_v, n_obs: int, cost_nats: float | None = None, obs_u=None, obs_v=None, lnZ=None):
    """A plane's ``(risk, ambiguity)`` from the :func:`step_efe` parts of its two axes.

    For the product state ``s_u ⊗ s_v`` with ``A = A_u ⊗ A_v``: ``q = q_u ⊗ q_v``,
    ``Σ q ln q = Σ q_u ln q_u + Σ q_v ln q_v``, ``h·s = h_u·s_u + h_v·s_v``.

    ``cost_nats=None`` (the paper's noiseless C): one-hot C over ``n_obs²`` cells with the EPS floor; the
    preferred cell is hit with probability ``q_hit,u · q_hit,v``, so ``risk = Σ q ln q − [H ln C_hit +
    (1 − H) ln C_miss]``. A finite ``cost_nats`` λ: ``C ∝ exp(−λ (|o_u − ō_u| + |o_v − ō_v|))``, a cost of λ
    nats per observation cell of distance from the preferred cell (``obs_u``, ``obs_v`` its indices), which
    factorizes: ``risk = Σ q ln q + λ (E|Δu| + E|Δv|) + ln Z_u + ln Z_v``.
    """
    ne_u, hit_u, amb_u, dist_u = parts_u
    ne_v, hit_v, amb_v, dist_v = parts_v
    if cost_nats is None:
        ln_hit, ln_miss = preference_hit_miss(n_obs * n_obs)
        H = hit_u * hit_v
        risk = ne_u + ne_v - (H * ln_hit + (1.0 - H) * ln_miss)
    else:
        if lnZ is None:  # callers may pass the (path-only) normalizer precomputed
            lnZ = (distance_preference_log_norm(obs_u, n_obs, cost_nats)
                   + distance_preference_log_norm(obs_v, n_obs, cost_nats))
        risk = ne_u + ne_v + cost_nats * (dist_u + dist_v) + lnZ
    return risk, amb_u + amb_v


def terminal_risk(fail_share: np.ndarray, goal_nats: float) -> np.ndarray:
    """KL of the task's end outcome from its preference: ``KL([F, 1 − F] ‖ [c, 1 − c])``, (...) -> (...).

    Two outcomes, not assembled (share ``F``) and assembled, with the preference ``ln C(assembled) −
    ln C(not) = goal_nats``, i.e. ``c = σ(−goal_nats)``. ``0 ln 0 = 0``; increasing in ``F`` for every
    ``F > e^{−goal_nats}``, and ``≈ goal_nats · F`` when ``goal_nats`` is large.
    """
    F = np.asarray(fail_share, dtype=float)
    ln_c, ln_not_c = -np.logaddexp(0.0, goal_nats), -np.logaddexp(0.0, -goal_nats)
    return xlogy(F, F) - F * ln_c + xlogy(1.0 - F, 1.0 - F) - (1.0 - F) * ln_not_c

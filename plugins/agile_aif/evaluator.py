"""The ``aif`` evaluator: expected free energy of every robot's realization of a nominal path.

The math lives in :mod:`agile_aif.discretize` (planes, windows, cells) and
:mod:`agile_aif.efe` (A, B, C, D, rollout, risk, ambiguity); this module
checks the inputs, batches all robots × planes × axes × windows into one
rollout and turns the arrays into Scores (eqs. 10-11).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from agile_aif import efe
from agile_aif.discretize import PLANE_COORDS, Windows, edge_floor, make_windows
from agile_core.errors import ConfigError
from agile_core.deviation import probability_of_best
from agile_core.evaluation import check_candidate, check_fail_share, check_nominal
from agile_core.interfaces import Candidate, EvaluationContext, NominalPath, Score, StepScores

DEFAULTS: dict[str, Any] = {
    "mode": "paper",
    "noise": "constant",
    "state_cells": 10,  # at least this many state cells per window axis (more when a wide blur needs room)
    "obs_cells": 8,  # observation cells per state_cells state cells
    "cell_size_m": None,  # None: the task grid (grid_for); a number: fixed state cells of that size
    "preference_cost_nats": 16.0,  # λ: cost of one unit of predicted probability outside the preferred cell
    # ln C(assembled) − ln C(not) of the task's end outcome: the paper's goal reward r_g = 1000 (eq. 3) read
    # as a log-preference (ln C = reward + const, as pymdp's C)
    "goal_preference_nats": 1000.0,
}

# The task grid (docs/evaluators.md): observation cells of the task's diametral clearance, kept between
# 1/OBS_SPAN[1] and 1/OBS_SPAN[0] of the largest Δx compared, and windows whose margin round the path holds
# RESOLVE_SIGMAS of that Δx (instead of absorbing it at the edge).
OBS_SPAN = (0.5, 2.0)  # the largest Δx spans between half an observation cell and two
RESOLVE_SIGMAS = 3.0
QUANTIZATION_VAR_CELLS2 = 1.0 / 12.0  # a position known to one cell is uniform over it: variance c²/12
WIDTH_LOG_STEP = 1e-3  # blur widths are rounded to this step in ln(σ) (0.1 %)
FALLBACK_OBS_CELL_M = 2e-4  # no clearance and every Δx zero: 0.2 mm observation cells


@dataclass(frozen=True)
class Grid:
    """One evaluation's discretization: state cells (m), cells per window axis, observation cells, block."""

    cell_size_m: float
    state_cells: int
    obs_cells: int
    block_cells: int

    @property
    def obs_cell_size_m(self) -> float:
        return self.cell_size_m * self.state_cells / self.obs_cells


def grid_for(dx_max_m: float, clearance_m: float | None, state_cells: int = 10, obs_cells: int = 8,
             cell_size_m: float | None = None) -> Grid:
    """The grid for robots whose largest Δx is ``dx_max_m`` on a task with diametral ``clearance_m``.

    Observation cell ``c_o = clip(clearance, Δx_max / OBS_SPAN[1], Δx_max / OBS_SPAN[0])``; state cells
    ``c_o · obs_cells / state_cells``; block of ``(state_cells − 2) // 2`` cells and a margin each side of
    ``⌈RESOLVE_SIGMAS · Δx_max / c⌉`` cells, rounded up so that observation cells tile the window. A fixed
    ``cell_size_m`` keeps the paper's grid (``state_cells`` × ``obs_cells``) but still widens the window.
    """
    B = max(1, (state_cells - 2) // 2)
    if cell_size_m is not None:
        c = float(cell_size_m)
    else:
        ref = clearance_m if (clearance_m is not None and np.isfinite(clearance_m) and clearance_m > 0) else None
        if dx_max_m > 0:
            c_o = float(np.clip(ref if ref is not None else dx_max_m, dx_max_m / OBS_SPAN[1], dx_max_m / OBS_SPAN[0]))
        else:
            c_o = ref if ref is not None else FALLBACK_OBS_CELL_M
        c = c_o * obs_cells / state_cells
    margin = int(np.ceil(RESOLVE_SIGMAS * dx_max_m / c - 1e-9))
    n = max(state_cells, B + 1 + 2 * margin)
    # observation cells must tile the window: n a multiple of state_cells / gcd(state_cells, obs_cells)
    unit = state_cells // int(np.gcd(state_cells, obs_cells))
    n = int(unit * np.ceil(n / unit))
    return Grid(c, n, n * obs_cells // state_cells, B)


# Robots × axes × steps batched at once: OpenBLAS goes multi-threaded on wider matrices, which on a
# small shared machine costs 10-100x (measured: a (8, 10) @ (10, 15000) product 1.3-12 ms, 8000 wide 46 µs).
ROBOT_BLOCK_COLUMNS = 6000


@dataclass
class AifDetails:
    """Everything behind the scores, for recordings and plots. R = feasible robots, W windows, L steps."""

    robots: list[str]  # (R,) feasible robot names
    candidate_index: np.ndarray  # (R,) index of each into the candidate list
    mode: str
    noise: str
    G: np.ndarray  # (R, 2, W, L) per robot, plane, window, step (0 where mask is False)
    risk: np.ndarray  # (R, 2, W, L)
    ambiguity: np.ndarray  # (R, 2, W, L)
    belief: np.ndarray | None  # (R, 2, W, L+1, N, N) s[..., i_v, i_u]; index 0 is eq. 7's s_1
    mask: np.ndarray  # (W, L) valid steps
    policy_step: np.ndarray  # (W, L) policy step (0..n-2) of each window step, -1 where masked
    point_index: np.ndarray  # (W, L+1) sub-point of each window point
    G_total: np.ndarray  # (R,) eq. 10
    G_plane: np.ndarray  # (R, 2)
    G_window: np.ndarray  # (R, W) summed over planes
    G_step: np.ndarray  # (R, 2, n-1) per policy step and plane
    probability: np.ndarray  # (R,) eq. 11
    nominal_sub_world_m: np.ndarray  # (n_sub, 3) nominal path with sub-steps
    pca_mean_world_m: np.ndarray  # (3,)
    pca_axes_world: np.ndarray  # (3, 3) rows PC1..PC3
    pca_eigenvalues_m2: np.ndarray  # (3,)
    plane_normal_world: np.ndarray  # (2, 3)
    plane_axes_world: np.ndarray  # (2, 2, 3) the (u, v) axes of each plane
    window_origin_world_m: np.ndarray  # (2, W, 3) world position of the corner of cell (0, 0)
    cell_size_m: float
    obs_cell_size_m: float
    state_cells: int
    obs_cells: int

    def step_beliefs(self) -> np.ndarray:
        """(R, 2, n-1, N, N) the belief grid at the end of every policy step (its last sub-step)."""
        if self.belief is None:
            raise ValueError("details were computed with beliefs=False")
        n_steps = self.G_step.shape[-1]
        w_of = np.zeros(n_steps, dtype=int)
        l_of = np.zeros(n_steps, dtype=int)
        w, l = np.nonzero(self.mask)  # in time order (windows, then steps)
        w_of[self.policy_step[w, l]] = w  # later sub-steps overwrite earlier ones
        l_of[self.policy_step[w, l]] = l
        return self.belief[:, :, w_of, l_of + 1]

    def cell_centres_world(self, plane: int, window: int) -> np.ndarray:
        """(N, N, 3) world position of every state cell centre of one window ([i_v, i_u])."""
        c = (np.arange(self.state_cells) + 0.5) * self.cell_size_m
        u, v = self.plane_axes_world[plane]
        o = self.window_origin_world_m[plane, window]
        return o + c[None, :, None] * u + c[:, None, None] * v


class AifEvaluator:
    """Active-Inference EFE evaluator (paper §III-C, §IV; corrected math in docs/evaluators.md)."""

    name = "aif"

    def __init__(self, mode: str = DEFAULTS["mode"], noise: str = DEFAULTS["noise"],
                 state_cells: int = DEFAULTS["state_cells"], obs_cells: int = DEFAULTS["obs_cells"],
                 cell_size_m: float | None = DEFAULTS["cell_size_m"],
                 preference_cost_nats: float | None = DEFAULTS["preference_cost_nats"],
                 goal_preference_nats: float | None = DEFAULTS["goal_preference_nats"]):
        opts = {"mode": mode, "noise": noise, "state_cells": state_cells, "obs_cells": obs_cells,
                "cell_size_m": cell_size_m}
        if opts["mode"] not in efe.MODES:
            raise ConfigError(f"evaluator 'aif': unknown mode '{opts['mode']}'; choose one of {', '.join(efe.MODES)}")
        if opts["noise"] not in efe.NOISES:
            raise ConfigError(
                f"evaluator 'aif': unknown noise '{opts['noise']}'; choose one of {', '.join(efe.NOISES)}"
            )
        n, m, c = opts["state_cells"], opts["obs_cells"], opts["cell_size_m"]
        if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool) and 2 <= n <= 1000):  # 1000: 4 s, 0.6 GB
            raise ConfigError(f"evaluator 'aif': state_cells must be an integer in 2..1000, got {n!r}")
        if not (isinstance(m, (int, np.integer)) and not isinstance(m, bool) and 1 <= m <= n):
            raise ConfigError(f"evaluator 'aif': obs_cells must be an integer in 1..state_cells ({n}), got {m!r}")
        if c is not None and not (isinstance(c, (int, float)) and np.isfinite(c) and c > 0):
            raise ConfigError(f"evaluator 'aif': cell_size_m must be a positive number of metres (or unset for the "
                              f"task grid), got {c!r}")
        lam = preference_cost_nats
        if lam is not None and not (isinstance(lam, (int, float)) and np.isfinite(lam) and lam > 0):
            raise ConfigError(f"evaluator 'aif': preference_cost_nats must be a positive number of nats (or None for "
                              f"the paper's EPS-floored one-hot C), got {lam!r}")
        goal = goal_preference_nats
        if goal is not None and not (isinstance(goal, (int, float)) and np.isfinite(goal) and goal > 0):
            raise ConfigError(f"evaluator 'aif': goal_preference_nats must be a positive number of nats (or None: the "
                              f"end outcome unscored), got {goal!r}")
        self.goal_preference_nats = None if goal is None else float(goal)
        self.mode, self.noise = opts["mode"], opts["noise"]
        self.state_cells, self.obs_cells = int(n), int(m)
        self.cell_size_m = None if c is None else float(c)
        self.preference_cost_nats = None if lam is None else float(lam)
        self._A: dict[tuple[int, int], np.ndarray] = {}
        self._cache: OrderedDict[bytes, Windows] = OrderedDict()
        self.last_grid: Grid | None = None

    def A(self, grid: Grid) -> np.ndarray:
        """(M, N) per-axis observation matrix of a grid."""
        key = (grid.state_cells, grid.obs_cells)
        if key not in self._A:
            self._A[key] = efe.overlap_matrix(*key)
        return self._A[key]

    def grid(self, dx_max_m: float, context: EvaluationContext | None) -> Grid:
        """The grid of one evaluation (:func:`grid_for` with the task's clearance from ``context``)."""
        clearance = None if context is None else context.clearance_m
        return grid_for(dx_max_m, clearance, self.state_cells, self.obs_cells, self.cell_size_m)

    @property
    def options(self) -> dict[str, Any]:
        return {
            "mode": self.mode,
            "noise": self.noise,
            "state_cells": self.state_cells,
            "obs_cells": self.obs_cells,
            "cell_size_m": self.cell_size_m,
            "preference_cost_nats": self.preference_cost_nats,
            "goal_preference_nats": self.goal_preference_nats,
        }

    # -- discretization (robot-independent, cached per path) -----------------
    def windows(self, positions_m: np.ndarray, grid: Grid) -> Windows:
        key = np.ascontiguousarray(positions_m).tobytes() + repr(grid).encode()
        win = self._cache.get(key)
        if win is None:
            win = make_windows(positions_m, grid.cell_size_m, grid.state_cells, grid.obs_cells, grid.block_cells)
            self._cache[key] = win
            if len(self._cache) > 16:
                self._cache.popitem(last=False)
        return win

    # -- the computation -----------------------------------------------------
    def _compute(self, nominal: NominalPath, candidates: Sequence[Candidate], context=None, beliefs: bool = False):
        """Per-step risk and ambiguity (R, 2, T) of the feasible candidates (and 1-D beliefs).

        Returns ``(idx, win, res, outside)``: ``outside`` maps a candidate index to the reason it was dropped
        (its realized start lies outside every window's grid).
        """
        pos = check_nominal(nominal, self.name)
        n = len(pos)
        idx = [i for i, c in enumerate(candidates) if c.feasible]
        checked = {i: check_candidate(candidates[i], n, self.name) for i in idx}
        dx_max = max((float(dx.max()) for dx, _ in checked.values()), default=0.0)
        grid = self.grid(dx_max, context)
        self.last_grid = grid
        win = self.windows(pos, grid)
        outside: dict[int, str] = {}
        for i in idx:
            p = checked[i][1]
            if p is None:
                continue
            k, f = win.seg_index[win.start], win.seg_frac[win.start][:, None]
            at_start = p[k] + f * (p[k + 1] - p[k])  # (W, 3)
            rel = win.axes.coords(at_start).T - win.lo_m  # (3, W)
            cell = edge_floor(rel / grid.cell_size_m)
            bad = (cell < 0) | (cell > grid.state_cells - 1)
            if bad.any():
                w = int(np.flatnonzero(bad.any(axis=0))[0])
                nom = win.coords_m[win.start[w]]
                off = float(np.linalg.norm(win.axes.coords(at_start[w]) - nom) * 1e3)
                half = 0.5 * grid.state_cells * grid.cell_size_m * 1e3
                outside[i] = (f"realized start of window {w} is {off:.3g} mm off the nominal path, outside the "
                              f"±{half:.3g} mm window of the grid (cells {grid.cell_size_m * 1e3:.3g} mm): "
                              f"the robot does not follow the path")
        idx = [i for i in idx if i not in outside]
        dxs = [checked[i][0] for i in idx]
        fails = [check_fail_share(candidates[i], n, self.name) for i in idx]
        real = [pos if checked[i][1] is None else checked[i][1] for i in idx]
        R = len(idx)
        if R == 0:
            return idx, win, None, outside
        # Robots in blocks of at most ROBOT_BLOCK_COLUMNS 1-D problems × steps (the cost is linear in robots).
        block = max(1, ROBOT_BLOCK_COLUMNS // (3 * win.n_steps))
        parts = [
            self._compute_block(win, real[a : a + block], dxs[a : a + block], fails[a : a + block], beliefs)
            for a in range(0, R, block)
        ]
        if len(parts) == 1:
            G, risk, amb, marginals = parts[0]
            return idx, win, (G, risk, amb, marginals, dxs), outside
        G, risk, amb = (np.concatenate([p[k] for p in parts]) for k in range(3))
        marginals = None
        if beliefs:
            marginals = tuple(np.concatenate([p[3][k] for p in parts]) for k in range(2))
        return idx, win, (G, risk, amb, marginals, dxs), outside

    def _cells(self, dx_m: np.ndarray, cell_m: float) -> np.ndarray:
        """Blur width in cells: Δx / cell, with the cell's own quantization variance (1/12 cell²) on the task grid."""
        sig = np.asarray(dx_m, dtype=float) / cell_m
        return np.sqrt(sig * sig + QUANTIZATION_VAR_CELLS2) if self.cell_size_m is None else sig

    @staticmethod
    def _lattice(sig: np.ndarray) -> np.ndarray:
        """Widths that vary along the path on a 0.1 % log lattice (monotone; equal stays equal): a slowly varying
        Δx then has few distinct widths, each one table and one product (the blur changes < 1e-3 relative)."""
        return np.exp(np.round(np.log(np.maximum(sig, 1e-300)) / WIDTH_LOG_STEP) * WIDTH_LOG_STEP)

    def _compute_block(self, win: Windows, real: list[np.ndarray], dxs: list[np.ndarray],
                       fails: list[np.ndarray | None], beliefs: bool):
        R = len(real)
        N, M, c = win.state_cells, win.obs_cells, win.cell_size_m
        A = self.A(Grid(c, N, M, win.block_cells))
        W, T = win.n_windows, win.n_steps

        # One 1-D problem per robot and principal axis (the planes share PC3).
        # The realized position at each window start (sub-points interpolate the realized path).
        k, f = win.seg_index[win.start], win.seg_frac[win.start][:, None]  # (W,), (W, 1)
        real_a = np.stack(real)  # (R, n, 3)
        at_start = real_a[:, k] + f * (real_a[:, k + 1] - real_a[:, k])  # (R, W, 3) world
        rel = win.axes.coords(at_start).transpose(0, 2, 1) - win.lo_m[None]  # (R, 3, W)
        # The realized start is the nominal start moved by its offset rounded to whole cells: a nominal point on a
        # cell edge must not change cell under a nanometre of IK residual (it did: +8 % G on the straight peg path).
        rel_nom = win.coords_m[win.start].T - win.lo_m  # (3, W)
        shift = np.round((rel - rel_nom[None]) / c)
        start_cell = np.clip(win.cell_start[None] + shift, 0, N - 1).astype(int)  # inside (checked in _compute)
        start_obs = np.clip(edge_floor((rel_nom[None] + shift * c) / win.obs_cell_size_m), 0, M - 1).astype(int)
        dx_a = np.stack(dxs)  # (R, n)
        if (dx_a == dx_a[:, :1]).all():  # static model: one width per robot
            sigma_start = sigma_step = np.repeat(self._cells(dx_a[:, 0], c), 3)[:, None]  # (R*3, 1)
        else:
            dx_sub = win.resample(dx_a.T).T  # (R, n_sub)
            sig = self._lattice(self._cells(dx_sub, c))
            sig_step = sig
            sigma_start = np.broadcast_to(sig[:, win.start][:, None, :], (R, 3, W)).reshape(R * 3, W)
            sigma_step = np.broadcast_to(sig_step[:, 1:][:, None, :], (R, 3, T)).reshape(R * 3, T)
        Q = R * 3
        shift, cum, obs_nom, gather = self._path_arrays(win, R)
        s1, s = efe.rollout(
            start_cell.reshape(Q, W),
            start_obs.reshape(Q, W),
            sigma_start,
            win.window_of,
            win.pos_in_window,
            shift,
            cum,
            sigma_step,
            A,
            mode=self.mode,
            noise=self.noise,
            gather_index=gather,
        )
        s = s.reshape(N, R, 3, T)  # cells first
        parts = efe.step_efe(s, A, obs_nom)  # 3 × (R, 3, T)
        risk = np.empty((R, 2, T))
        amb = np.empty((R, 2, T))
        for p, (du, dv) in enumerate(PLANE_COORDS):
            risk[:, p], amb[:, p] = efe.plane_efe([x[:, du] for x in parts], [x[:, dv] for x in parts], M,
                                                  self.preference_cost_nats, lnZ=self._ln_norm(win, p))
        f = None if all(x is None for x in fails) else np.stack(
            [np.zeros(len(dxs[0])) if x is None else x for x in fails])  # (R, n)
        if self.preference_cost_nats is not None and f is not None:
            # The share of parts on which the object has been stopped off its path (caught on a ledge) is
            # observed outside the preferred cell with certainty: λ per step and plane (the preference's cost).
            risk += self.preference_cost_nats * win.resample(f.T).T[:, None, 1:]
        if self.goal_preference_nats is not None and f is not None:
            # The end outcome: on the share of parts it does not assemble (caught, or jammed) the task misses
            # its goal, scored once per robot against the goal's preference (half on each plane's last step).
            risk[:, :, -1] += 0.5 * efe.terminal_risk(f[:, -1], self.goal_preference_nats)[:, None]
        marginals = None
        if beliefs:
            marginals = (s1.reshape(N, R, 3, W).transpose(1, 2, 3, 0), s.transpose(1, 2, 3, 0))
        return risk + amb, risk, amb, marginals

    def _ln_norm(self, win: Windows, plane: int):
        """(T,) ln Z of the plane's distance preference at every step (path-only, cached with the windows)."""
        if self.preference_cost_nats is None:
            return None
        key = ("lnZ", self.preference_cost_nats)
        if key not in win.scratch:
            per_axis = efe.distance_preference_log_norm(win.obs_to, win.obs_cells, self.preference_cost_nats)  # (3, T)
            win.scratch[key] = [per_axis[du] + per_axis[dv] for du, dv in PLANE_COORDS]
        return win.scratch[key][plane]

    def _path_arrays(self, win: Windows, R: int):
        """Robot-independent per-step arrays for a block of R robots, cached with the path's windows."""
        key = ("block", R)
        if key not in win.scratch:
            T = win.n_steps
            shift = np.ascontiguousarray(np.broadcast_to(win.cell_to - win.cell_from, (R, 3, T)).reshape(R * 3, T))
            cum = np.ascontiguousarray(
                np.broadcast_to(win.cell_from - win.cell_start[:, win.window_of], (R, 3, T)).reshape(R * 3, T)
            )
            obs = np.ascontiguousarray(np.broadcast_to(win.obs_to, (R, 3, T)))
            gather = efe.constant_gather_index(cum + shift, win.window_of, win.n_windows, win.state_cells)
            win.scratch[key] = (shift, cum, obs, gather)
        return win.scratch[key]

    def _plane_beliefs(self, win: Windows, s1: np.ndarray, s: np.ndarray) -> np.ndarray:
        """1-D marginals (R, 3, W, N), (R, 3, T, N) -> grids (R, 2, W, L+1, N_v, N_u)."""
        R, N = s.shape[0], win.state_cells
        W, L = win.n_windows, win.max_len
        per_point = np.empty((R, 3, W, L + 1, N))
        per_point[:, :, :, 0] = s1
        per_point[:, :, :, 1:] = win.padded(s.transpose(0, 1, 3, 2)).transpose(0, 1, 3, 4, 2)
        # Padding repeats the window's last state so every grid is a distribution.
        last = per_point[:, :, np.arange(W), win.length]  # (R, 3, W, N)
        pad = ~np.concatenate([np.ones((W, 1), bool), win.mask], axis=1)  # (W, L+1)
        per_point = np.where(pad[None, None, :, :, None], last[:, :, :, None], per_point)
        grids = [per_point[:, d[1], ..., :, None] * per_point[:, d[0], ..., None, :] for d in PLANE_COORDS]
        return np.stack(grids, axis=1)

    def details(self, nominal_world: NominalPath, candidates: Sequence[Candidate], beliefs: bool = True,
                context: EvaluationContext | None = None) -> AifDetails:
        """All arrays behind :meth:`evaluate` (feasible robots inside the grid only)."""
        idx, win, res, _ = self._compute(nominal_world, candidates, context, beliefs=beliefs)
        n = len(nominal_world)
        R, W, L, T = len(idx), win.n_windows, win.max_len, win.n_steps
        if res is None:
            G = risk = amb = np.zeros((0, 2, T))
            belief = np.zeros((0, 2, W, L + 1, win.state_cells, win.state_cells)) if beliefs else None
        else:
            G, risk, amb, marg, _ = res
            belief = self._plane_beliefs(win, *marg) if beliefs else None
        G_step = np.zeros((R, 2, n - 1))
        G_window = np.zeros((R, W))
        if R:
            np.add.at(G_step, (slice(None), slice(None), win.step_of_transition), G)
            G_window = np.add.reduceat(G.sum(axis=1), win.first_step, axis=1)
        G_total = G.sum(axis=(1, 2))
        ax = win.axes
        origin = np.empty((2, W, 3))
        pts = win.point_index()
        for p, d in enumerate(PLANE_COORDS):
            depth = win.coords_m[pts, p].mean(axis=1)  # (W,) mean coordinate along the plane's normal
            origin[p] = (
                ax.mean_m
                + win.lo_m[d[0]][:, None] * ax.axes[d[0]]
                + win.lo_m[d[1]][:, None] * ax.axes[d[1]]
                + depth[:, None] * ax.axes[p]
            )
        return AifDetails(
            robots=[candidates[i].name for i in idx],
            candidate_index=np.array(idx, dtype=int),
            mode=self.mode,
            noise=self.noise,
            G=win.padded(G),
            risk=win.padded(risk),
            ambiguity=win.padded(amb),
            belief=belief,
            mask=win.mask,
            policy_step=win.padded(win.step_of_transition, fill=-1),
            point_index=pts,
            G_total=G_total,
            G_plane=G.sum(axis=2),
            G_window=G_window,
            G_step=G_step,
            probability=self._probability(candidates, idx, G_total, res, context) if R else np.zeros(0),
            nominal_sub_world_m=ax.mean_m + win.coords_m @ ax.axes,
            pca_mean_world_m=ax.mean_m,
            pca_axes_world=ax.axes,
            pca_eigenvalues_m2=ax.eigenvalues_m2,
            plane_normal_world=ax.axes[:2].copy(),
            plane_axes_world=np.stack([ax.axes[list(d)] for d in PLANE_COORDS]),
            window_origin_world_m=origin,
            cell_size_m=win.cell_size_m,
            obs_cell_size_m=win.obs_cell_size_m,
            state_cells=win.state_cells,
            obs_cells=win.obs_cells,
        )

    @staticmethod
    def _probability(candidates, idx, totals, res, context) -> np.ndarray:
        """P(this robot gives the best outcome) among the scored robots (agile_core.deviation.probability_of_best)."""
        dx_last = [d[-1] for d in res[4]]
        samples = None if context is None else context.outcome_samples
        return probability_of_best([candidates[i].name for i in idx], totals, dx_last, samples)

    def evaluate(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                 context: EvaluationContext | None = None) -> list[Score]:
        """One Score per candidate (same order): score = G (eq. 10), probability = P(best outcome) (eq. 11's role)."""
        return self._scores(nominal_world, candidates, *self._compute(nominal_world, candidates, context), context)

    def scores_and_steps(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                         context: EvaluationContext | None = None):
        """``(evaluate(...), step_scores(...))`` from one computation (the threshold evaluator needs both)."""
        res = self._compute(nominal_world, candidates, context)
        return self._scores(nominal_world, candidates, *res, context), self._steps(*res, len(candidates))

    def _scores(self, nominal_world, candidates, idx, win, res, outside, context=None) -> list[Score]:
        out: list[Score | None] = [None] * len(candidates)
        if res is not None:
            G, risk, amb, _, dxs = res
            totals = G.sum(axis=(1, 2))
            prob = self._probability(candidates, idx, totals, res, context)
            grid = {"cell_size_m": win.cell_size_m, "state_cells": win.state_cells, "obs_cells": win.obs_cells,
                    "obs_cell_size_m": win.obs_cell_size_m}
            normals = [[round(float(x), 6) for x in v] for v in win.axes.axes[:2]]
            G_plane, risk_plane, amb_plane = G.sum(axis=2), risk.sum(axis=2), amb.sum(axis=2)  # (R, 2)
            window_G = np.round(np.add.reduceat(G.sum(axis=1), win.first_step, axis=1), 6).tolist()
            worst = G.reshape(len(idx), -1).argmax(axis=1)
            for r, i in enumerate(idx):
                p_, t_ = divmod(int(worst[r]), win.n_steps)
                out[i] = Score(
                    name=candidates[i].name,
                    feasible=True,
                    score=float(totals[r]),
                    probability=float(prob[r]),
                    dx_mm=float(dxs[r].max() * 1e3),
                    reasons=list(candidates[i].reasons),
                    breakdown={
                        "evaluator": self.name,
                        **self.options,
                        "grid": grid,
                        "G": float(totals[r]),
                        "risk": float(risk_plane[r].sum()),
                        "ambiguity": float(amb_plane[r].sum()),
                        "planes": [
                            {
                                "plane": p,
                                "normal": normals[p],
                                "G": float(G_plane[r, p]),
                                "risk": float(risk_plane[r, p]),
                                "ambiguity": float(amb_plane[r, p]),
                            }
                            for p in range(2)
                        ],
                        "window_G": window_G[r],
                        "worst_step": {
                            "step": int(win.step_of_transition[t_]),
                            "window": int(win.window_of[t_]),
                            "plane": int(p_),
                            "G": float(G[r, p_, t_]),
                        },
                        "n_windows": int(win.n_windows),
                        "n_steps": len(nominal_world) - 1,
                        "n_substeps": int(win.n_steps),
                    },
                )
        for i, c in enumerate(candidates):
            if out[i] is None:
                out[i] = Score(
                    name=c.name,
                    feasible=False,
                    score=None,
                    probability=None,
                    dx_mm=None,
                    reasons=list(c.reasons) + ([outside[i]] if i in outside else []) or ["infeasible"],
                )
        return out

    def step_scores(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                    context: EvaluationContext | None = None) -> StepScores:
        """Per-step G of every feasible robot (threshold evaluator, plots, recordings)."""
        return self._steps(*self._compute(nominal_world, candidates, context), len(candidates))

    def step_beliefs(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                     context: EvaluationContext | None = None) -> dict[str, np.ndarray]:
        """{robot: (2, n-1, N, N)} the state belief grid at the end of every policy step."""
        d = self.details(nominal_world, candidates, context=context)
        grids = d.step_beliefs()  # (R, 2, n-1, N, N)
        return {name: grids[i] for i, name in enumerate(d.robots)}

    def _steps(self, idx, win, res, outside, n_candidates: int) -> StepScores:
        values: list[np.ndarray | None] = [None] * n_candidates
        if res is not None:
            for r, i in enumerate(idx):
                values[i] = res[0][r]  # (2, T) in time order
        names = [
            f"plane {p} (normal PC{p + 1} = [{', '.join(f'{x:.2f}' for x in win.axes.axes[p])}])" for p in range(2)
        ]
        return StepScores(
            values=values,
            policy_step=win.step_of_transition,
            window=win.window_of,
            plane_names=names,
            quantity="G",
        )

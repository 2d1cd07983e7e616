"""From a 3-D nominal path to projection planes, sliding windows and cells (paper §IV-A/B), pure math, no I/O.

* PCA of the nominal path: the principal axes PC1..PC3 (largest eigenvalue
  first). The two axes with the largest eigenvalues are the *normals* of the
  two projection planes: plane 0 has normal PC1 and is spanned by (PC2, PC3),
  plane 1 has normal PC2 and is spanned by (PC1, PC3). Eigenvalues that tie
  (collinear or stationary paths) have no preferred eigenvectors; the tied
  subspace is then spanned by the world axes x, y, z projected into it
  (Gram-Schmidt, largest projection first), so the result is deterministic.
* Sub-steps: a policy step longer than a window block (``block_cells`` cells)
  along any principal axis is split into equal straight pieces (the policy's
  actions are straight Cartesian moves, paper §III-A).
* Windows: a path-anchored lattice of blocks of ``block_cells`` cells; a
  window is a run of points in one block plus the first point of the next
  block, so each step (transition) belongs to exactly one window. Its grid of
  ``state_cells``² cells of ``cell_size_m`` is centred (to the nearest cell of
  a lattice whose cells are centred on the first nominal point) on the points
  it holds; the same time segmentation serves both planes. The nominal path
  keeps at least half a cell of margin to the window edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Plane p uses PCA coordinates PLANE_COORDS[p] (its normal is PC(p+1)).
PLANE_COORDS = ((1, 2), (0, 2))
TIE_RTOL = 1e-9
TIE_ATOL_M2 = 1e-24  # (1e-12 m)²: below this an eigenvalue is zero


@dataclass(frozen=True)
class PrincipalAxes:
    mean_m: np.ndarray  # (3,) centroid of the nominal path (world)
    axes: np.ndarray  # (3, 3) rows PC1, PC2, PC3 (unit, world)
    eigenvalues_m2: np.ndarray  # (3,) descending
    tied: tuple[tuple[int, ...], ...]  # groups of tied eigenvalue indices

    def coords(self, positions_m: np.ndarray) -> np.ndarray:
        """(..., 3) world -> (..., 3) coordinates along PC1..PC3 from the centroid."""
        return (positions_m - self.mean_m) @ self.axes.T


def _fix_sign(v: np.ndarray) -> np.ndarray:
    k = int(np.argmax(np.abs(v) > np.abs(v).max() * (1 - 1e-9)))  # first near-largest component
    return v if v[k] > 0 else -v


def principal_axes(positions_m: np.ndarray) -> PrincipalAxes:
    """PCA of (n, 3) positions with a deterministic basis for tied eigenvalues."""
    mean = positions_m.mean(axis=0)
    X = positions_m - mean
    cov = X.T @ X / len(X)
    w, V = np.linalg.eigh(cov)
    w, V = w[::-1].clip(min=0.0), V[:, ::-1]
    tol = TIE_RTOL * max(w[0], 0.0) + TIE_ATOL_M2
    groups: list[list[int]] = [[0]]
    for i in (1, 2):
        (groups[-1].append(i) if w[groups[-1][-1]] - w[i] <= tol else groups.append([i]))
    axes = np.empty((3, 3))
    for g in groups:
        Q = V[:, g]  # (3, k) basis of the eigenspace
        if len(g) == 1:
            axes[g[0]] = _fix_sign(Q[:, 0])
            continue
        basis: list[np.ndarray] = []
        for idx in g:
            best, best_norm = None, -1.0
            for e in np.eye(3):
                p = Q @ (Q.T @ e)
                for b in basis:
                    p = p - b * (b @ p)
                norm = np.linalg.norm(p)
                if norm > best_norm + 1e-9:
                    best, best_norm = p, norm
            best = best / best_norm
            best[np.abs(best) < 1e-12] = 0.0  # exact world axes stay exact
            best = best / np.linalg.norm(best)
            basis.append(best)
            axes[idx] = _fix_sign(best)
    return PrincipalAxes(mean, axes, w, tuple(tuple(g) for g in groups if len(g) > 1))


@dataclass(frozen=True)
class Windows:
    """The nominal path cut into W windows holding T = n_sub - 1 steps in time order.

    Cells are per principal axis (3 of them): plane 0 uses axes (1, 2), plane
    1 axes (0, 2); a window's grid along an axis is the same in both planes.
    """

    axes: PrincipalAxes
    cell_size_m: float
    state_cells: int
    obs_cells: int
    block_cells: int
    seg_index: np.ndarray  # (n_sub,) policy step each sub-point starts from (last point: n-2)
    seg_frac: np.ndarray  # (n_sub,) fraction along that step
    step_of_transition: np.ndarray  # (T,) policy step (0..n-2) of each sub-step
    coords_m: np.ndarray  # (n_sub, 3) nominal PCA coordinates
    start: np.ndarray  # (W,) sub-point index of each window's first point
    length: np.ndarray  # (W,) steps in each window (>= 1)
    window_of: np.ndarray  # (T,) window of each step
    pos_in_window: np.ndarray  # (T,) 0 for a window's first step
    lo_m: np.ndarray  # (3, W) lower window edge along each principal axis
    cell_start: np.ndarray  # (3, W) nominal state cell of each window's first point
    cell_from: np.ndarray  # (3, T) nominal state cell where each step starts
    cell_to: np.ndarray  # (3, T) ... and ends
    obs_to: np.ndarray  # (3, T) nominal observation cell where each step ends (C)
    scratch: dict = field(default_factory=dict, compare=False, repr=False)  # evaluators' per-path caches

    @property
    def n_windows(self) -> int:
        return len(self.start)

    @property
    def n_steps(self) -> int:
        return len(self.window_of)

    @property
    def max_len(self) -> int:
        return int(self.length.max())

    @property
    def obs_cell_size_m(self) -> float:
        return self.cell_size_m * self.state_cells / self.obs_cells

    @property
    def first_step(self) -> np.ndarray:
        """(W,) index of each window's first step (steps are in time order, windows contiguous)."""
        return np.concatenate([[0], np.cumsum(self.length)[:-1]])

    @property
    def mask(self) -> np.ndarray:
        """(W, L) True where a window has a step."""
        return np.arange(self.max_len)[None, :] < self.length[:, None]

    def padded(self, x: np.ndarray, fill: float = 0.0) -> np.ndarray:
        """(..., T) per-step values -> (..., W, L) per window and step."""
        out = np.full(x.shape[:-1] + (self.n_windows, self.max_len), fill, dtype=x.dtype)
        out[..., self.window_of, self.pos_in_window] = x
        return out

    def point_index(self) -> np.ndarray:
        """(W, L+1) sub-point index of each window point (padding repeats the last)."""
        t = np.arange(self.max_len + 1)
        return self.start[:, None] + np.minimum(t[None, :], self.length[:, None])

    def resample(self, values: np.ndarray) -> np.ndarray:
        """Per-policy-point values (n, ...) -> per sub-point (n_sub, ...) by linear interpolation."""
        k, f = self.seg_index, self.seg_frac
        f = f.reshape(f.shape + (1,) * (values.ndim - 1))
        return values[k] + f * (values[k + 1] - values[k])


def block_cells_for(state_cells: int) -> int:
    """Largest block whose run plus one step fits in the window with a cell of margin each side."""
    return max(1, (state_cells - 2) // 2)


EDGE_TOL_CELLS = 1e-9  # a point on a cell edge (they are, by design: obs edges cut state cells) goes up, whatever the rounding


def edge_floor(x: np.ndarray) -> np.ndarray:
    """``floor`` that puts a value within :data:`EDGE_TOL_CELLS` below an integer on it (translation-invariant cells)."""
    return np.floor(np.asarray(x) + EDGE_TOL_CELLS)


def make_windows(positions_m: np.ndarray, cell_size_m: float, state_cells: int, obs_cells: int,
                 block_cells: int | None = None) -> Windows:
    """Cut an (n, 3) world path (n >= 2, finite; checked by the caller) into windows.

    ``block_cells`` (default :func:`block_cells_for` of ``state_cells``) may be smaller, leaving a wider margin
    round the path in each window (room for a wide blur).
    """
    axes = principal_axes(positions_m)
    w = axes.coords(positions_m)  # (n, 3)
    n = len(w)
    B = block_cells_for(state_cells) if block_cells is None else min(int(block_cells), block_cells_for(state_cells))
    block_m = B * cell_size_m
    step = np.abs(np.diff(w, axis=0)).max(axis=1)  # (n-1,)
    pieces = np.maximum(1, np.ceil(step / block_m - 1e-9)).astype(int)
    seg = np.repeat(np.arange(n - 1), pieces)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    frac = (np.arange(len(seg)) - first) / pieces[seg]
    seg_index = np.concatenate([seg, [n - 2]])
    seg_frac = np.concatenate([frac, [1.0]])
    coords = w[seg_index] + seg_frac[:, None] * (w[seg_index + 1] - w[seg_index])  # (n_sub, 3)
    n_sub = len(coords)

    block = edge_floor((coords - coords[0]) / block_m + 0.5)  # (n_sub, 3) path-anchored lattice
    new = np.any(block[1:] != block[:-1], axis=1)  # (n_sub-1,) point t+1 enters a new block
    starts = np.concatenate([[0], np.nonzero(new)[0] + 1])
    starts = starts[starts < n_sub - 1]  # a window needs at least one step
    ends = np.concatenate([starts[1:], [n_sub - 1]])
    length = ends - starts
    W = len(starts)

    window_of = np.repeat(np.arange(W), length)  # (T,)
    pos = np.arange(n_sub - 1) - starts[window_of]
    c_obs = cell_size_m * state_cells / obs_cells
    # Window extent along each axis: its points are start .. start+length.
    ext_min = np.minimum(np.minimum.reduceat(coords[:-1], starts, axis=0), coords[ends])  # (W, 3)
    ext_max = np.maximum(np.maximum.reduceat(coords[:-1], starts, axis=0), coords[ends])
    # Grids share one lattice whose cells are centred on the first nominal point, so that
    # a stationary coordinate sits mid-cell rather than on an edge (where rounding decides).
    edge0 = coords[0] - 0.5 * cell_size_m  # (3,)
    centre = 0.5 * (ext_min + ext_max)
    lo = (edge0 + cell_size_m * edge_floor((centre - edge0) / cell_size_m - 0.5 * state_cells + 0.5)).T  # (3, W)

    # Each step's start and end point in its own window's grid (a boundary point is in two windows).
    rel_from = coords[:-1].T - lo[:, window_of]  # (3, T)
    rel_to = coords[1:].T - lo[:, window_of]
    cell_from = np.clip(edge_floor(rel_from / cell_size_m), 0, state_cells - 1).astype(int)
    cell_to = np.clip(edge_floor(rel_to / cell_size_m), 0, state_cells - 1).astype(int)
    obs_to = np.clip(edge_floor(rel_to / c_obs), 0, obs_cells - 1).astype(int)
    first_step = np.concatenate([[0], np.cumsum(length)[:-1]])
    cell_start = cell_from[:, first_step]  # a window's first step starts at its first point

    return Windows(
        axes=axes,
        cell_size_m=cell_size_m,
        state_cells=state_cells,
        obs_cells=obs_cells,
        block_cells=B,
        seg_index=seg_index,
        seg_frac=seg_frac,
        step_of_transition=seg,
        coords_m=coords,
        start=starts,
        length=length,
        window_of=window_of,
        pos_in_window=pos,
        lo_m=lo,
        cell_start=cell_start,
        cell_from=cell_from,
        cell_to=cell_to,
        obs_to=obs_to,
    )

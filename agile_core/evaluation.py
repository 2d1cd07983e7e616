"""Helpers every evaluator may use: input checks and eq. 11's softmax (pure, no I/O)."""

from __future__ import annotations

import numpy as np

from agile_core.errors import AgileError
from agile_core.interfaces import Candidate, NominalPath


def softmax_neg(G: np.ndarray) -> np.ndarray:
    """Eq. 11's ``σ(−G)`` over the given robots (stable: shifted by the minimum)."""
    z = np.exp(-(G - G.min()))
    return z / z.sum()


def check_nominal(nominal: NominalPath, evaluator: str) -> np.ndarray:
    """(n, 3) finite positions with n >= 2, or an AgileError saying what is wrong."""
    pos = np.asarray(nominal.positions_m, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3 or len(pos) < 2:
        raise AgileError(
            f"evaluator '{evaluator}': nominal path of task '{nominal.task}' has {len(pos)} point(s) "
            f"(shape {pos.shape}); at least 2 are needed to have a step to evaluate"
        )
    bad = ~np.isfinite(pos).all(axis=1)
    if bad.any():
        raise AgileError(
            f"evaluator '{evaluator}': nominal path of task '{nominal.task}' has non-finite positions at "
            f"point(s) {np.nonzero(bad)[0][:5].tolist()}; re-export the path"
        )
    return pos


def check_fail_share(c: Candidate, n: int, evaluator: str) -> np.ndarray | None:
    """A candidate's (n,) ``fail_share`` (None: it has none), validated: shares in [0, 1], non-decreasing."""
    if c.fail_share is None:
        return None
    f = np.asarray(c.fail_share, dtype=float)
    if f.shape != (n,) or not np.all(np.isfinite(f)) or f.min() < 0 or f.max() > 1 or np.any(np.diff(f) < -1e-12):
        raise AgileError(f"evaluator '{evaluator}': robot '{c.name}' has a fail_share of shape {f.shape} (range "
                         f"{np.nanmin(f) if f.size else 'empty'} … {np.nanmax(f) if f.size else 'empty'}); expected ({n},) "
                         f"non-decreasing shares in [0, 1]")
    return f


def check_candidate(c: Candidate, n: int, evaluator: str) -> tuple[np.ndarray, np.ndarray | None]:
    """A feasible candidate's (n,) dx_m and (n, 3) realized positions (or None), validated."""
    dx = np.asarray(c.dx_m, dtype=float)
    if dx.shape != (n,):
        raise AgileError(f"evaluator '{evaluator}': robot '{c.name}' has dx_m of shape {dx.shape}; expected ({n},)")
    if not np.isfinite(dx).all() or (dx < 0).any():
        raise AgileError(
            f"evaluator '{evaluator}': robot '{c.name}' has a negative or non-finite displacement error dx_m "
            f"(min {np.nanmin(dx) if np.isfinite(dx).any() else 'nan'}); check its stiffness and repeatability"
        )
    pos = c.positions_m
    if pos is not None:
        pos = np.asarray(pos, dtype=float)
        if pos.shape != (n, 3):
            raise AgileError(
                f"evaluator '{evaluator}': robot '{c.name}' realized {pos.shape[0]} positions; expected ({n}, 3)"
            )
        if not np.isfinite(pos).all():
            raise AgileError(
                f"evaluator '{evaluator}': robot '{c.name}' is marked feasible but its realized path has "
                f"non-finite positions"
            )
    return dx, pos

"""Robot-specific realization of a path: what each robot does to it, as a force-normalized deviation.

Pure math, no I/O. Three models (``MODELS``); the default is ``physical``.

``paper`` (eqs. 4-6 of the paper; ``static`` is the old name): ``F_i = k_i x_i``,
``k_ref = mean_i k_i``, ``dx_i = F_i / k_ref`` with the catalogue stiffness
``k_i`` and repeatability ``x_i``; constant along the path, no localization.

``physical`` (default): the contact force with which the part holds the
object off its commanded pose -- the quantity the physics check measures --
from every error source the physics has, force-normalized like the paper,
``dx_i(t) = F_i(t) / k_ref`` (docs/physics.md §3a has the derivation):

* the lateral error ``e = e_t(t) + N(0, (σ_loc² + σ_rep²) I₂)``: the cell's
  part-localization error ``σ_loc`` (m, 1 σ per axis, one value for every
  robot: :data:`DEFAULT_LOCALIZATION_MM`), the robot's ISO 9283 repeatability
  ``σ_rep = r / RP_PER_SIGMA`` (m), and the trail ``e_t(t)`` (m, a vector across
  the axis): where joint friction leaves the tip behind each command under the
  stiffness ``k``, from the controller's stick-slip along the solved path
  (:mod:`agile_core.stick_slip`) -- at the hold too, where the path left the
  joints in their dead band;
* ``F_lat = k · E[max(0, |e| − c_r)]`` inside the fit (``c_r`` half the task's
  diametral clearance), zero above the part's mouth; for a tool that trails a
  tilt (the stick-slip's turn) ``k · E[d(e)]`` with ``d`` the distance to the
  lens where both the tip and the tool's section at the mouth are within
  ``c_r`` of the bore's axis (:func:`tilted_fit_distance_m`); at the hold (the path's
  last point) of a fit that is not round, ``k · E[d(e, h)]``: the distance to
  the free region the task's geometry leaves at the height ``h`` the tip stops
  short of its seat (:class:`LateralRegion`, :mod:`agile_core.free_region`), the
  trail with its direction in the part's frame;
* the seat: the part's error along the axis ``z ~ N(0, σ_loc² + σ_rep²)``; one
  that sits closer than measured meets the object before the command ends,
  ``F_seat = k · max(0, z − g)`` with ``g`` the command's distance from the seat
  (the task's ``seat_gap_m`` at the assembled pose; :func:`expected_seat_force_n`);
* the stall: a tool that trails a tilt the bore does not admit (the tilt from
  the controller's stick-slip along the solved path, :mod:`agile_core.stick_slip`) meets the
  walls in two points, which must turn it against the joints' friction
  torque; their friction holds the peg back (:func:`stall`), and the part then
  holds it with the impedance's push ``F_ax``; ``F = √(F_lat² + max(F_ax, F_seat)²)``.

The friction figures come from the robot's joint Coulomb losses ``f_j``
(N·m) at each posture ``q(t)`` of its solved path (:func:`friction_terms`,
:mod:`agile_core.stick_slip`): the robot model's ``joint_frictionloss_nm()``
(robosuite: its MJCF, as robosuite simulates it) or the YAML's
``joint_frictionloss_nm``; a robot with neither gets a printed fallback reason
(no friction term). The friction torque is split between tip and null space as
the impedance controller does, by the joint inertia ``M(q)`` (the robot model's
``joint_inertia_kgm2(q)``; a redundant arm without it: the minimum-norm split
and a printed reason). Nothing is fitted: every figure is a catalogue value, a
cell or task setting or read from the robot model.

``configuration`` (the paper's future work): eqs. 4-6 per path point with
``k_i`` and ``x_i`` along the direction of motion ``d`` from the arm's posture.
A joint-space stiffness ``K_q`` and joint repeatability ``Sigma_q`` map to the
tool as compliance ``C_x = J K_q^-1 J^T``, stiffness along d ``k_d = 1 / (d^T
C_x d)``, positioning covariance ``Sigma_x = J Sigma_q J^T``, error along d
``x_d = sqrt(d^T Sigma_x d)``, with ``K_q`` and ``Sigma_q`` uniform over the
joints and calibrated so that at the home posture along the tool axis they are
the YAML values. With ``s = d^T J J^T d``: ``F = k x sqrt(s_ref / s)``.

**Outcome samples** (:func:`outcome_samples`): the same model drawn on
``N_OUTCOME_SAMPLES`` parts, the localization error shared by every robot
(common random numbers, as in the physics check), each robot's repeatability
its own, trail and stall deterministic, gives every robot's predicted hold
force per draw (a predicted jam: no outcome); the share of draws in which a
robot's force is the lowest is the probability that it gives the best outcome
(:func:`best_outcome_probability`).
"""
from __future__ import annotations

import zlib
from functools import lru_cache
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.special import ndtr

from agile_core import slide_off, stick_slip
from agile_core.path_timing import smoothstep_rate
from agile_core.task_space import task_split, tip_jacobian

MODELS = ("physical", "paper", "configuration")
ALIASES = {"static": "paper"}  # the paper model's old name
DEFAULT_MODEL = "physical"
DEFAULT_LOCALIZATION_MM = 0.3  # the cell's part-localization error, 1 sigma per axis (a structured-light camera)

# ISO 9283 pose repeatability RP = mean(l) + 3 std(l), l ~ chi(3) * sigma: RP / sigma.
CHI3_MEAN = 2.0 * np.sqrt(2.0 / np.pi)
CHI3_STD = np.sqrt(3.0 - CHI3_MEAN**2)
RP_PER_SIGMA = CHI3_MEAN + 3.0 * CHI3_STD  # ≈ 3.616

# The cell's contact and controller figures the physics check simulates (one source of truth: it imports them).
CONTACT_FRICTION = 0.3  # sliding friction of object on part (machined metal / hard plastic, dry)
ROT_LEVER_M = 0.15  # the controller's rotational stiffness k_r = k · L²: a tip push and a tilt of the tool cost alike
STALL_DEPTH_CELLS = 256  # insertion depths the quasi-static stall balance is evaluated at (D / 255 apart)

N_OUTCOME_SAMPLES = 4000
OUTCOME_SEED = 20261215
JAM_NOTE_SHARE = 0.05  # a robot predicted to jam on this share of parts or more gets the reason in its report
TIE_N = 1e-3  # predicted forces closer than this (N) are the same outcome (the physics check's tie)


def force_normalized_dx_m(stiffness_n_per_m, repeatability_m) -> np.ndarray:
    """Paper eqs. 4-6: (r,) stiffness, (r,) repeatability -> (r,) dx in metres."""
    k = np.asarray(stiffness_n_per_m, dtype=float)
    x = np.asarray(repeatability_m, dtype=float)
    if k.shape != x.shape or k.ndim != 1 or len(k) == 0:
        raise ValueError(f"stiffness {k.shape} and repeatability {x.shape} must be equal non-empty (r,) arrays")
    if np.any(k <= 0) or np.any(x < 0) or not (np.all(np.isfinite(k)) and np.all(np.isfinite(x))):
        raise ValueError(f"stiffness must be > 0 and repeatability >= 0, got {k.tolist()} and {x.tolist()}")
    force_n = k * x  # eq. 4
    k_ref = k.mean()  # eq. 5
    return force_n / k_ref  # eq. 6


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(norm < 1e-12) or not np.all(np.isfinite(norm)):
        raise ValueError(f"{what} must be non-zero finite vectors")
    return v / norm


def motion_directions(positions_m: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """(n, 3) positions -> (n, 3) unit directions of motion (central differences).

    Where the path does not move (e.g. pure rotation while screwing) the
    nearest moving step's direction is used; if nothing moves, ``fallback``
    (3,) or (n, 3).
    """
    p = np.asarray(positions_m, dtype=float)
    n = len(p)
    fb = np.broadcast_to(_unit(np.asarray(fallback, dtype=float), "fallback direction"), (n, 3))
    if n < 2:
        return fb.copy()
    v = np.gradient(p, axis=0)  # (n, 3)
    norm = np.linalg.norm(v, axis=1)
    moving = norm > 1e-9
    if not moving.any():
        return fb.copy()
    idx = np.flatnonzero(moving)
    nearest = idx[np.abs(np.arange(n)[:, None] - idx[None, :]).argmin(axis=1)]  # (n,)
    return v[nearest] / norm[nearest, None]


def directional_gain(J_lin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """s = d^T J J^T d for (n, 3, dof) Jacobians and (n, 3) unit directions -> (n,) in m^2/rad^2."""
    Jt_d = np.einsum("nij,ni->nj", J_lin, direction)  # (n, dof)
    return np.einsum("nj,nj->n", Jt_d, Jt_d)


@dataclass(frozen=True)
class JointModel:
    """Uniform joint stiffness (N m/rad) and repeatability (rad) of one robot."""

    stiffness_nm_per_rad: float
    repeatability_rad: float


def calibrate_joint_model(
    J_lin_ref: np.ndarray, d_ref: np.ndarray, stiffness_n_per_m: float, repeatability_m: float
) -> JointModel:
    """K_q, sigma_q such that along ``d_ref`` (3,) at the reference Jacobian (3, dof) the tool has the catalogue values."""
    d = _unit(np.asarray(d_ref, dtype=float), "reference direction")
    s_ref = float(directional_gain(np.asarray(J_lin_ref, dtype=float)[None], d[None])[0])
    if s_ref < 1e-12:
        raise ValueError("the reference posture is singular along the reference direction; choose another home posture")
    return JointModel(stiffness_n_per_m * s_ref, repeatability_m / np.sqrt(s_ref))


@dataclass
class Realization:
    """Per path point, one robot: stiffness, positioning error and dx along the motion (and what made them)."""

    stiffness_n_per_m: np.ndarray  # (n,)
    error_m: np.ndarray  # (n,) the error whose force dx normalizes (paper: x; physical: expected interference)
    dx_m: np.ndarray  # (n,)
    sources: dict = field(default_factory=dict)  # per source, its value in the model's units (for reports)
    offset_m: np.ndarray | None = None  # (n, 3) expected displacement of the tip off the solved path, world
    fail_share: np.ndarray | None = None  # (n,) share of parts stopped off the path by each point (the last: not assembled)


def configuration_realization(
    J_lin: np.ndarray, direction: np.ndarray, joint: JointModel, k_ref_n_per_m: float
) -> Realization:
    """(n, 3, dof) Jacobians, (n, 3) unit directions -> per-point k_d, x_d and dx = k_d x_d / k_ref."""
    s = np.maximum(directional_gain(J_lin, direction), 1e-18)  # (n,)
    k_d = joint.stiffness_nm_per_rad / s  # 1 / (d^T J K_q^-1 J^T d)
    x_d = joint.repeatability_rad * np.sqrt(s)  # sqrt(d^T J Sigma_q J^T d)
    return Realization(k_d, x_d, k_d * x_d / k_ref_n_per_m)


def sigma_from_repeatability_m(repeatability_m) -> np.ndarray | float:
    """Per-axis standard deviation (m) of a Gaussian whose ISO 9283 RP is ``repeatability_m``."""
    return np.asarray(repeatability_m, dtype=float) / RP_PER_SIGMA


def lateral_basis(direction: np.ndarray) -> np.ndarray:
    """(n, 3) unit directions -> (n, 2, 3) two orthonormal vectors perpendicular to each."""
    d = np.asarray(direction, dtype=float)
    helper = np.where(np.abs(d[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))  # (n, 3)
    u1 = np.cross(d, helper)
    u1 /= np.linalg.norm(u1, axis=1, keepdims=True)
    u2 = np.cross(d, u1)
    return np.stack([u1, u2], axis=1)


def friction_terms(J_tip: np.ndarray, frictionloss_nm: np.ndarray, translations: np.ndarray,
                   M: np.ndarray | None = None) -> np.ndarray:
    """What joint Coulomb friction resists at the tip, per point and direction: forces (n, k) N.

    J_tip (n, 6, dof), frictionloss (dof,) N·m, translations (n, k, 3) unit vectors, M (n, dof, dof) the
    joint-space inertia or None. For a unit tip translation ``w = [u; 0]`` with the orientation held the
    joints move by ``J̄ w`` (the dynamically consistent inverse ``J̄ = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹`` of the impedance
    controller, whose posture spring works in the null space that split leaves) and the friction it meets is
    ``Σ_j f_j |(J̄ w)_j|`` (virtual work).
    """
    return np.einsum("ndk,d->nk", np.abs(_joint_rates(J_tip, translations, M)),
                     np.asarray(frictionloss_nm, dtype=float))


def _joint_rates(J_tip: np.ndarray, translations: np.ndarray, M: np.ndarray | None) -> np.ndarray:
    """(n, dof, k) joint motion ``J̄ [u; 0]`` per unit tip translation ``u`` (n, k, 3), the orientation held."""
    MinvJt, A = task_split(J_tip, M)
    rhs = np.zeros((len(translations), 6, translations.shape[1]))
    rhs[:, :3] = np.swapaxes(translations, 1, 2)
    return MinvJt @ np.linalg.solve(A, rhs)


@lru_cache(maxsize=1)
def _polar_normal_2d() -> tuple[np.ndarray, np.ndarray]:
    """A product rule for a 2-D standard normal: ((K, 2) nodes, (K,) weights summing to 1), read-only.

    Radially Gauss-Laguerre in ``s = |z|²/2`` (32 nodes, out to |z| ≈ 15: the far tail a small error has in a
    fit stays positive), evenly spaced angles (24). Symmetric under the angle step and under z -> -z, so the
    mean of a convex function of ``μ + σ z`` is non-decreasing in σ and |μ|: the model's monotonicity survives.
    """
    s, w = np.polynomial.laguerre.laggauss(32)
    phi = np.arange(24) * (2.0 * np.pi / 24)
    r = np.sqrt(2.0 * s)
    z = (r[:, None, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)[None]).reshape(-1, 2)
    weights = np.repeat(w / w.sum() / len(phi), len(phi))
    z.flags.writeable = weights.flags.writeable = False
    return z, weights


@lru_cache(maxsize=1)
def _hermite_normal() -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Hermite rule for a 1-D standard normal: ((24,) nodes, (24,) weights summing to 1), read-only."""
    z, w = np.polynomial.hermite_e.hermegauss(24)
    w = w / w.sum()
    z.flags.writeable = w.flags.writeable = False
    return z, w


def expected_interference_offset_m(offset_m, sigma_m, radial_clearance_m) -> np.ndarray:
    """``E[max(0, |μ + e| − c)]`` for ``e ~ N(0, σ² I₂)`` and a lateral offset ``μ`` of length ``offset_m`` (n,).

    By the rule of :func:`_polar_normal_2d` (the Rice distribution has no closed form for this mean; at
    μ = 0 it is within 0.2 % of the Rayleigh ``σ √(2π) Φ(−c/σ)`` for c/σ ≤ 0.33, the shipped cell's, and
    within 1.4 % up to c/σ = 1.8: ``tests/test_threshold.py::test_reference_robot_under_each_deviation_model``).
    """
    mu = np.atleast_1d(np.asarray(offset_m, dtype=float))
    sigma = np.broadcast_to(np.asarray(sigma_m, dtype=float), mu.shape)
    z, w = _polar_normal_2d()
    r = np.hypot(mu[:, None] + sigma[:, None] * z[None, :, 0], sigma[:, None] * z[None, :, 1])  # (n, K)
    return np.maximum(0.0, r - radial_clearance_m) @ w


def tilted_fit_distance_m(tip_m: np.ndarray, mouth_offset_m: np.ndarray, radial_clearance_m: float) -> np.ndarray:
    """How far (m) a tilted peg's tip at lateral offsets ``tip_m`` (..., 2) is from where the bore lets it be.

    A peg whose section at the part's mouth sits ``s`` = ``mouth_offset_m`` (..., 2; broadcast against
    ``tip_m``) off its tip (the tilt times the depth in) fits where both are within ``c_r`` of the bore's
    axis: ``|x| ≤ c_r`` and ``|x + s| ≤ c_r``, the lens of two disks, and the wall holds the tip by its
    distance to it (``s = 0``: ``max(0, |x| − c_r)``). At ``|s| ≥ 2 c_r`` the lens is a point: the peg is in
    two-point contact, the bore turns it back to what it admits (the stall's couple, :func:`stall`) and holds
    the tip at ``−c_r ŝ``.
    """
    x = np.asarray(tip_m, dtype=float)
    s = np.asarray(mouth_offset_m, dtype=float)
    x0, x1, s0, s1 = x[..., 0], x[..., 1], s[..., 0], s[..., 1]  # components: hypot beats norm on (..., 2)
    r = float(radial_clearance_m)
    n = np.hypot(s0, s1)
    tilted = n > 0
    safe = np.where(tilted, n, 1.0)
    u0, u1 = np.where(tilted, s0 / safe, 1.0), np.where(tilted, s1 / safe, 0.0)  # ŝ
    d1 = np.hypot(x0, x1)
    d2 = np.hypot(x0 + s0, x1 + s1)
    tol = r * (1.0 + 1e-12)
    # the nearest point of each circle, where it lies in the other disk
    k1 = r / np.where(d1 > 0, d1, 1.0)
    ok1 = (d1 > r) & (np.hypot(k1 * x0 + s0, k1 * x1 + s1) <= tol)
    k2 = r / np.where(d2 > 0, d2, 1.0)
    ok2 = (d2 > r) & (np.hypot(k2 * (x0 + s0) - s0, k2 * (x1 + s1) - s1) <= tol)
    half = np.sqrt(np.maximum(0.0, r * r - 0.25 * n * n))  # half the chord; the corners at −s/2 ± half ŝ⊥
    m0, m1 = x0 + 0.5 * s0, x1 + 0.5 * s1
    corner = np.minimum(np.hypot(m0 + half * u1, m1 - half * u0), np.hypot(m0 - half * u1, m1 + half * u0))
    lens = np.minimum(corner, np.minimum(np.where(ok1, d1 - r, np.inf), np.where(ok2, d2 - r, np.inf)))
    lens = np.where((d1 <= r) & (d2 <= r), 0.0, lens)
    point = np.hypot(x0 + r * u0, x1 + r * u1)  # two-point contact: the tip at −c_r ŝ
    return np.where(n >= 2.0 * r, point, lens)


def expected_tilted_interference_m(offset_m: np.ndarray, sigma_m: float, mouth_offset_m: np.ndarray,
                                   radial_clearance_m: float) -> np.ndarray:
    """``E[d(μ + e)]`` (m), per point (n,): :func:`tilted_fit_distance_m` for ``e ~ N(0, σ² I₂)`` around the
    offsets ``μ`` (n, 2) with the mouth offsets (n, 2), by the rule of :func:`_polar_normal_2d`. The distance
    to a convex set is convex, so the mean is non-decreasing in σ."""
    z, w = _polar_normal_2d()
    mu = np.asarray(offset_m, dtype=float)
    s = np.asarray(mouth_offset_m, dtype=float)
    tilted = np.hypot(s[:, 0], s[:, 1]) > 0  # (n,)
    out = np.empty(len(mu))
    out[~tilted] = expected_interference_offset_m(np.hypot(mu[~tilted, 0], mu[~tilted, 1]), sigma_m,
                                                  radial_clearance_m)  # a straight tool: the Rice mean
    if tilted.any():
        d = tilted_fit_distance_m(mu[tilted, None, :] + float(sigma_m) * z[None], s[tilted, None, :],
                                  radial_clearance_m)  # (m, K)
        out[tilted] = d @ w
    return out


def expected_seat_force_n(k_n_per_m: float, sigma_m: float, gap_m, push_n=0.0) -> np.ndarray:
    """``E[max(a, k (z − m))]`` for ``z ~ N(0, σ²)``: the axial force on the seat, per point (n,).

    The part sits ``z`` off its measured pose along the axis (the localization and repeatability error, σ per
    axis as across it); the command ends ``m = gap_m`` above the seat, so a part that sits more than ``m``
    closer holds the object back with the spring's push ``k (z − m)``; ``a`` (``push_n``) is what already holds
    it (the stall's push), the shallower stop wins. Closed form ``a + k σ ψ((m + a/k) / σ)`` with the normal
    partial expectation ``ψ(u) = φ(u) − u (1 − Φ(u))``; non-decreasing in σ and a, non-increasing in m.
    """
    m = np.asarray(gap_m, dtype=float)
    a = np.broadcast_to(np.asarray(push_n, dtype=float), m.shape)
    if not sigma_m > 0:
        return np.maximum(a, -k_n_per_m * m)
    with np.errstate(invalid="ignore"):
        u = (m + a / k_n_per_m) / sigma_m
        psi = np.where(np.isfinite(u), np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi) - u * ndtr(-u), 0.0)
    return a + k_n_per_m * sigma_m * psi


@dataclass(frozen=True)
class LateralRegion:
    """Where the part lets the object be across the fit's axis, per height above its assembled pose.

    ``support_m[j, k]`` is the support function of the free region at height ``heights_m[j]`` along the unit
    normal ``normals[k]`` (part frame x, y): ``max n_k · p`` over the free offsets ``p`` of the object from its
    assembled position (``-inf``: nothing is free at that height). Measured in the task's collision geometry
    (:mod:`agile_core.free_region`). The wall holds a tip commanded at ``p`` back by ``k · d(p)`` with ``d`` the
    distance to the region's convex hull, ``max_k (n_k · p − support_k)⁺`` (exact at a face, within
    ``1 − cos(π/N)`` of it at a corner).
    """

    heights_m: np.ndarray  # (H,) 0 … the task's success tolerance
    normals: np.ndarray  # (N, 2)
    support_m: np.ndarray  # (H, N)

    @classmethod
    def from_rays(cls, heights_m, directions, start_m, end_m) -> "LateralRegion":
        """From rays: along ``directions`` (N, 2) the object is free from ``start_m`` to ``end_m`` (H, N) m
        (nan: nowhere on that ray; ``end_m`` inf: to the probe's reach); the normals are the directions."""
        u = np.asarray(directions, dtype=float)
        proj = u @ u.T  # (rays, normals)
        a = np.asarray(start_m, dtype=float)[:, :, None]  # (H, rays, 1)
        b = np.asarray(end_m, dtype=float)[:, :, None]
        with np.errstate(invalid="ignore"):
            far = np.where(np.isinf(b), np.where(proj[None] > 1e-9, np.inf, a * proj[None]), b * proj[None])
            near = a * proj[None]
            s = np.where(np.isnan(a), -np.inf, np.maximum(near, far)).max(axis=1)  # (H, normals)
        return cls(np.asarray(heights_m, dtype=float), u, s)

    def round_radius_m(self, rel: float = 0.1) -> float | None:
        """Its radius when it is the same disk at every height, else None; within ``rel``: a bore of 8 or more
        facets (an octagon's corners are 8 % farther than its faces) counts as round."""
        s = self.support_m
        if not np.all(np.isfinite(s)) or s.min() <= 0:
            return None
        return float(s.min()) if s.max() <= (1.0 + rel) * s.min() else None

    def _rows(self, heights_m) -> np.ndarray:
        """Per height, the row of the first probed height at or above it that has room (else the last that has)."""
        ok = np.isfinite(self.support_m).any(axis=1)
        j = np.clip(np.searchsorted(self.heights_m, np.asarray(heights_m, dtype=float) - 1e-12), 0,
                    len(self.heights_m) - 1)
        rows = np.flatnonzero(ok)
        if len(rows) == 0:
            raise ValueError("the lateral region has no free offset at any height: the object cannot be assembled")
        up = np.searchsorted(rows, j)
        return np.where(up < len(rows), rows[np.minimum(up, len(rows) - 1)], rows[-1])

    def _distance_m(self, p: np.ndarray, support_m: np.ndarray) -> np.ndarray:
        """(S,) distance of (S, 2) offsets to the hull of support (N,) or (S, N)."""
        return np.maximum(0.0, (p @ self.normals.T - support_m).max(axis=1))

    def interference_m(self, offset_m: np.ndarray, heights_m) -> np.ndarray:
        """(S,) distance (m) of (S, 2) offsets to the region at (S,) heights (0 inside)."""
        p = np.asarray(offset_m, dtype=float)
        return self._distance_m(p, self.support_m[self._rows(np.broadcast_to(heights_m, p.shape[:1]))])

    def mean_interference_m(self, mu_m: np.ndarray, sigma_m: float, heights_m, weights) -> float:
        """``E[d(μ + e, h)]`` for ``e ~ N(0, σ² I₂)`` (:func:`_polar_normal_2d`) and heights ``h`` with ``weights``."""
        z, w = _polar_normal_2d()
        p = np.asarray(mu_m, dtype=float)[None] + float(sigma_m) * z  # (K, 2)
        rows = self._rows(heights_m)
        total = 0.0
        for row in np.unique(rows):
            d = self._distance_m(p, self.support_m[row]) @ w
            total += float(np.sum(np.asarray(weights, dtype=float)[rows == row])) * float(d)
        return total


@dataclass(frozen=True)
class Ledges:
    """Where the object catches on the part on its way in, offset across its motion (part frame x, y).

    Per caught ray ``j``: an object whose offset ``e`` from its nominal way in has ``normals[j] · e >
    support_m[j]`` lands on a face across its motion there (a latch lip, a part's top face beyond the tip's
    lead-in) and stays at path point ``path_index[j]`` while the command goes on
    (:func:`agile_core.free_region.probe_ledges`). Empty arrays: nothing to catch on.
    """

    path_index: np.ndarray  # (J,) the path point at which the object is stopped
    normals: np.ndarray  # (J, 2)
    support_m: np.ndarray  # (J,)
    depth_m: np.ndarray  # (J,) the tip's depth in the part there

    def first_caught(self, lag_m: np.ndarray, offsets_m: np.ndarray, slide_m: np.ndarray | None = None) -> np.ndarray:
        """(S,) the first path point at which each offset (S, 2) catches, the lag (n, 2) at each ledge's point
        added; n (the path's length) where it never does. ``slide_m`` (n, 2): where the tip slides to on landing
        at each ledge's point (:mod:`agile_core.slide_off`); an overlap it slides back over does not catch."""
        n = len(lag_m)
        if len(self.path_index) == 0:
            return np.full(len(offsets_m), n)
        reach = np.sum(np.asarray(lag_m, dtype=float)[self.path_index] * self.normals, axis=1) - self.support_m  # (J,)
        if slide_m is not None:
            reach = reach - np.maximum(0.0, -np.sum(np.asarray(slide_m, dtype=float)[self.path_index]
                                                    * self.normals, axis=1))
        caught = np.asarray(offsets_m, dtype=float) @ self.normals.T + reach[None] > 0.0  # (S, J)
        return np.where(caught, self.path_index[None], n).min(axis=1)

    def caught_share(self, lag_m: np.ndarray, sigma_m: float, slide_m: np.ndarray | None = None) -> np.ndarray:
        """(n,) the share of parts on which the object has caught by each path point: offsets ``N(0, σ² I₂)``
        around the lag (:func:`_polar_normal_2d`), the slide-off as in :meth:`first_caught`."""
        z, w = _polar_normal_2d()
        first = self.first_caught(lag_m, float(sigma_m) * z, slide_m)  # (K,)
        return np.cumsum(np.bincount(np.minimum(first, len(lag_m)), weights=w, minlength=len(lag_m) + 1))[:-1]


@dataclass(frozen=True)
class Fit:
    """The fit a path goes into: how deep each commanded point is in it and what it allows (SI units)."""

    depth_m: np.ndarray  # (n,) commanded insertion depth of the tip below the part's mouth (<= 0: outside the fit)
    engaged_m: float  # D: the depth of the assembled pose
    radial_clearance_m: float  # c_r: half the diametral clearance
    success_tolerance_m: float  # a stall shorter than this still counts as assembled
    axis_world: np.ndarray | None = None  # (3,) unit direction into the part (world); None: the path's own motion
    friction: float = CONTACT_FRICTION  # μ of object on part
    seat_gap_m: float = 0.0  # along the axis, from the assembled pose to where the part stops the object (inf: nothing)
    # Where the object can be across the axis at the hold (None: a disk of radius radial_clearance_m), in the
    # frame of lateral_axes_world (2, 3): the part's x and y in the world.
    region: LateralRegion | None = None
    lateral_axes_world: np.ndarray | None = None
    ledges: Ledges | None = None  # where the object catches on its way in (None: not probed)
    # (n,) the path time of each point (agile_core.path_timing.path_times_s; the cell's clock runs it through
    # its smoothstep); None: not timed, no slide-off on the ledges
    time_s: np.ndarray | None = None

    @property
    def diametral_clearance_m(self) -> float:
        return 2.0 * self.radial_clearance_m


def _onset_index(onset_m: float, D: float, G: int) -> int:
    """First of the G stall-grid depths (0 … D) at or past the two-point contact's onset (G: none)."""
    return int(np.clip(np.ceil(onset_m / max(D, 1e-300) * (G - 1)), 0, G)) if np.isfinite(onset_m) else G


def _two_point_resistance(fit: Fit, tilt_friction_nm, k_rot_nm_per_rad: float, depth_m: np.ndarray) -> np.ndarray:
    """``2 μ (τ_f − k_r c / ℓ)⁺ / ℓ`` (N): the wall friction of two-point contact at depths ℓ (0 at ℓ = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        couple = np.maximum(0.0, tilt_friction_nm - k_rot_nm_per_rad * fit.diametral_clearance_m / depth_m)
        return np.where(depth_m > 0, 2.0 * fit.friction * couple / depth_m, 0.0)


def stall(fit: Fit, k_n_per_m: float, axial_friction_n: np.ndarray, tilt_friction_nm: np.ndarray,
          onset_m: float, k_rot_nm_per_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quasi-static stall of a compliantly held peg (Whitney's two-point contact), per point (n,):
    (stall depth m, force N, depth of the free dead band alone m).

    At commanded depth ``ℓ_cmd(t)`` the impedance pushes the tip at depth ℓ with ``k (ℓ_cmd − ℓ) − F_a`` (its own
    axial joint friction ``F_a`` subtracted). A trailing tilt θ₀ makes two-point contact from the depth
    ``ℓ₀ = c / θ₀`` (``onset_m``; inf: never) on; past it the walls must hold the peg against the friction
    moment ``τ_f`` that tilts it (``θ₀ = τ_f / k_r`` where nothing holds it), helped by the rotational spring at
    the tilt the bore allows (c / ℓ): a couple ``M(ℓ) = (τ_f − k_r c / ℓ)⁺ = k_r (θ₀ − c / ℓ)⁺`` (zero up to the
    onset) of two normal forces ``M / ℓ`` whose friction ``2 μ M / ℓ`` holds the peg
    back. The tip stops at the first depth ≥ ℓ₀ where the push no longer beats that friction (or where the
    push is spent: the free dead band, no contact force); the force the part then holds it with is the push.
    """
    D = float(fit.engaged_m)
    grid = np.linspace(0.0, D, STALL_DEPTH_CELLS)  # (G,)
    cmd = np.clip(np.asarray(fit.depth_m, dtype=float), 0.0, D)  # (n,)
    F_a = np.asarray(axial_friction_n, dtype=float)[:, None]  # (n, 1)
    tau = np.asarray(tilt_friction_nm, dtype=float)[:, None]
    push = k_n_per_m * (cmd[:, None] - grid[None]) - F_a  # (n, G)
    resist = _two_point_resistance(fit, tau, k_rot_nm_per_rad, grid[None])  # (n, G)
    G = len(grid)
    idx = np.arange(G)
    free = np.where(push <= 0, idx, G - 1).min(axis=1)  # (n,) the free dead band (or the end of the fit)
    at = free
    i0 = _onset_index(onset_m, D, G)
    if i0 < G:  # the first stuck depth from the onset on
        stuck = np.where((push <= resist) & (idx[None] >= i0), idx, G)  # (n, G)
        at = np.minimum(free, stuck.min(axis=1))
    force = np.where(at < free, np.maximum(0.0, push[np.arange(len(cmd)), at]), 0.0)
    return np.minimum(grid[at], cmd), force, np.minimum(grid[free], cmd)


def stall_depths(fit: Fit, k_n_per_m: float, axial_friction_n: float, tilt_friction_nm: float, onset_m: float,
                 k_rot_nm_per_rad: float, command_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`stall` at one posture for many commanded end depths (S,) in the part's true frame (a part
    localized off along the axis moves the command's end by its error): (stall depth m, force N), each (S,).

    The same balance on the same grid, solved per command by thresholds instead of per (S, G) cell: at
    grid depth ℓ_j the push ``k (ℓ_cmd − ℓ_j) − F_a`` is spent where ``ℓ_cmd ≤ ℓ_j + F_a / k`` and stuck (from
    the onset on) where ``ℓ_cmd ≤ h_j = ℓ_j + (resist_j + F_a) / k``; the first such j is a search in the
    running maximum of ``h``. A command past the fit's end leaves the tip at the end (the seat takes over).
    """
    D = float(fit.engaged_m)
    grid = np.linspace(0.0, D, STALL_DEPTH_CELLS)  # (G,)
    G = len(grid)
    cmd = np.maximum(np.asarray(command_m, dtype=float), 0.0)  # (S,)
    F_a = float(axial_friction_n)
    free = np.minimum(np.searchsorted(grid, cmd - F_a / k_n_per_m, side="left"), G - 1)  # (S,)
    at = free
    i0 = _onset_index(onset_m, D, G)
    if i0 < G:
        resist = _two_point_resistance(fit, tilt_friction_nm, k_rot_nm_per_rad, grid[i0:])
        h = np.maximum.accumulate(grid[i0:] + (resist + F_a) / k_n_per_m)
        at = np.minimum(free, i0 + np.searchsorted(h, cmd, side="left"))
    push = k_n_per_m * (cmd - grid[np.minimum(at, G - 1)]) - F_a
    force = np.where(at < free, np.maximum(0.0, push), 0.0)
    return np.minimum(grid[np.minimum(at, G - 1)], cmd), force


def success_probability(fit: Fit, k_n_per_m: float, axial_friction_n: float, tilt_friction_nm: float,
                        onset_m: float, k_rot_nm_per_rad: float, sigma_m: float) -> float:
    """The share of parts the robot assembles: the command's end sits ``z ~ N(0, σ²)`` deep in the true part
    (its localization along the axis), and the tip must end within the tolerance of the assembled pose.

    The stall depth is non-decreasing in the command (:func:`stall_depths`), so success is ``z ≥ z*`` and the
    share ``Φ(−z*/σ)``; ``z*`` is located on 481 commands over ±6σ (to σ/40).
    """
    D, tol = float(fit.engaged_m), float(fit.success_tolerance_m)
    z = np.linspace(-6.0, 6.0, 481) * sigma_m if sigma_m > 0 else np.zeros(1)
    depth, _ = stall_depths(fit, k_n_per_m, axial_friction_n, tilt_friction_nm, onset_m, k_rot_nm_per_rad, D + z)
    ok = D - depth <= tol
    if ok.all() or not ok.any():
        return float(ok[len(ok) // 2])
    i = int(np.argmax(ok))
    return float(ndtr(-0.5 * (z[i - 1] + z[i]) / sigma_m))


NO_FRICTION_NOTE = ("no joint friction figures (robot model without joint_frictionloss_nm(), YAML without "
                    "'joint_frictionloss_nm: [...]' N·m per joint): the physical Δx counts no friction trail and no stall")


def jam_note(sources: dict) -> str:
    """The reason a robot is predicted to jam, in the user's units."""
    fit = sources["fit"]
    share = 1.0 - sources["stall_success"]
    where = (f"{sources['stall_short_mm']:.1f} mm short of the assembled pose" if sources["stall_short_mm"] >
             fit.success_tolerance_m * 1e3 else "short of the assembled pose where the part sits farther than measured")
    return (f"predicted to jam on {share:.0%} of parts, {where} (tolerance "
            f"{fit.success_tolerance_m * 1e3:.3g} mm): it trails a tilt of {sources['tilt_rad'] * 1e3:.1f} mrad "
            f"into a fit that admits {sources['bore_tilt_rad'] * 1e3:.1f} mrad, and its joint friction "
            f"({sources['tilt_friction_nm'][-1]:.2f} N·m against the tilt) holds the peg in two-point contact; "
            f"a stiffer setting or an arm with less joint friction inserts")


def catch_note(sources: dict, ledges: Ledges) -> str:
    """The reason a robot is predicted to catch on a ledge on its way in, in the user's units."""
    share = sources["caught_share"]
    i = int(np.argmax(np.diff(share, prepend=0.0)))  # the path point where most parts catch
    lag = sources["moving_lag_xy_mm"][i] * 1e-3
    slide = sources.get("slide_off_xy_mm", np.zeros_like(sources["moving_lag_xy_mm"]))[i] * 1e-3
    rows = np.flatnonzero(ledges.path_index == i)
    back = np.maximum(0.0, -(ledges.normals[rows] @ slide))  # (r,) how far it slides back off each
    j = rows[np.argmin(ledges.support_m[rows] + back - ledges.normals[rows] @ lag)]  # the nearest ledge there
    n = ledges.normals[j]
    sigma = float(np.hypot(sources["localization_sigma_mm"], sources["repeatability_sigma_mm"]))
    slid = max(0.0, -float(n @ slide))
    return (f"predicted to catch on a ledge {ledges.depth_m[j] * 1e3:.3g} mm into the part on {share[-1]:.0%} of "
            f"parts: a face across its way in {ledges.support_m[j] * 1e3:.2f} mm off its path toward part "
            f"({n[0]:+.2f}, {n[1]:+.2f}); its joints' friction drags the tip {float(n @ lag) * 1e3:+.2f} mm toward it "
            f"while it moves{f' and landing throws it {slid * 1e3:.2f} mm back off' if slid > 0 else ''}, "
            f"the part's error and its repeatability (σ {sigma:.2f} mm) the rest; less joint "
            f"friction, a stiffer setting, another posture or a better part localization catches less")


NO_INERTIA_NOTE = ("no joint_inertia_kgm2(q) in the robot model: the friction of this redundant arm is split "
                   "between tip and null space by the minimum-norm inverse, not its controller's inertia-weighted one")


NO_SLIDE_NOTE = ("no joint_inertia_kgm2(q) in the robot model: a tip landing on a ledge is taken to stay where it "
                 "lands (no slide-off), so its caught share is the quasi-static probe's")


def _slide_off(fit: Fit, J_tip: np.ndarray, M: np.ndarray | None, k_n_per_m: float, at: np.ndarray,
               lateral_axes: np.ndarray) -> np.ndarray | None:
    """(n, 2) where the tip slides to after landing on a ledge at path points ``at`` (nan elsewhere; the fit's
    lateral frame), from its mobility ``J M⁻¹ Jᵀ`` there (:mod:`agile_core.slide_off`); None without ``M`` or
    without the path's timing."""
    if M is None or fit.time_s is None or fit.axis_world is None or fit.ledges is None:
        return None
    out = np.full((len(J_tip), 2), np.nan)
    axis = np.asarray(fit.axis_world, dtype=float)
    for i in at:
        Jp = J_tip[i, :3]  # (3, dof) the tip's translation
        W = Jp @ np.linalg.solve(M[i], Jp.T)  # (3, 3) 1/kg
        depth = float(np.mean(fit.ledges.depth_m[fit.ledges.path_index == i]))
        out[i] = slide_off.slide_off_m(W, axis, lateral_axes, _speed_at_m_per_s(fit, int(i), depth), fit.friction,
                                       k_n_per_m)
    return out


def _speed_at_m_per_s(fit: Fit, i: int, depth_m: float) -> float:
    """The commanded speed into the part where the segment arriving at point ``i`` reaches ``depth_m``, on the
    cell's clock: the segment's speed in path time times the smoothstep's rate there (agile_core.path_timing)."""
    t = np.asarray(fit.time_s, dtype=float)
    dep = np.asarray(fit.depth_m, dtype=float)
    span, dt = dep[i] - dep[i - 1], t[i] - t[i - 1]
    if not (span > 0 and dt > 0):
        return 0.0
    tau = t[i - 1] + float(np.clip((depth_m - dep[i - 1]) / span, 0.0, 1.0)) * dt
    return span / dt * float(smoothstep_rate(tau, t[-1]))


def joint_inertia_kgm2(robot_model, q_path: np.ndarray) -> np.ndarray | None:
    """(n, dof, dof) joint-space inertia along the path from the robot model's ``joint_inertia_kgm2(q)``, or None
    when the model has none (the documented fallback, :data:`NO_INERTIA_NOTE`); checked symmetric positive."""
    get = getattr(robot_model, "joint_inertia_kgm2", None)
    if not callable(get):
        return None
    M = np.stack([np.asarray(get(q), dtype=float) for q in q_path])
    dof = q_path.shape[1]
    if M.shape[1:] != (dof, dof) or not np.all(np.isfinite(M)) or not np.allclose(M, np.swapaxes(M, 1, 2), atol=1e-9):
        raise ValueError(f"joint_inertia_kgm2(q) must give a finite symmetric ({dof}, {dof}) matrix, got {M.shape[1:]}")
    if np.any(np.linalg.eigvalsh(M)[:, 0] <= 0):
        raise ValueError("joint_inertia_kgm2(q) must be positive definite (the links' inertia plus the rotors')")
    return M


_TURN_CACHE: dict = {}  # (robot, path, friction) -> (n, 3): the stick-slip is deterministic, 0.5-0.9 ms per point
_INERTIA_CACHE: dict = {}  # (robot, path) -> (n, dof, dof) or None: a warm allocation re-reads the same postures
_CACHE_SIZE = 512  # entries per cache, the oldest dropped first


def _memo(cache: dict, key, make):
    """``cache[key]``, made by ``make()`` the first time (at most :data:`_CACHE_SIZE` entries, oldest out)."""
    if key not in cache:
        value = make()
        if len(cache) >= _CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = value
    return cache[key]


def _path_inertia(robot_model, spec, path) -> np.ndarray | None:
    """:func:`joint_inertia_kgm2` along ``path`` (cached per robot and solved path; read-only)."""
    def make():
        M = joint_inertia_kgm2(robot_model, path.q)
        if M is not None:
            M.flags.writeable = False
        return M

    return _memo(_INERTIA_CACHE, (spec.model_dump_json(), np.asarray(path.q, dtype=float).tobytes()), make)


def _tool_turn(robot_model, spec, path, frictionloss_nm: np.ndarray, k_n_per_m: float,
               M: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """((n, 3) m, (n, 3) rad): how far the tip lags each command of ``path`` and how the tool turns away from it
    (:func:`stick_slip.quasi_static_path`)."""
    def inertia_at(q: np.ndarray) -> np.ndarray:
        M_q = joint_inertia_kgm2(robot_model, np.asarray(q)[None])
        assert M_q is not None  # the model has joint_inertia_kgm2(): M is not None
        return M_q[0]

    def make():
        T_flange_tip = np.linalg.inv(path.T_world_flange[0]) @ path.T_world_object[0]
        return stick_slip.quasi_static_path(path.q, robot_model.fk, robot_model.jacobian_world,
                                            None if M is None else inertia_at, T_flange_tip, k_n_per_m,
                                            ROT_LEVER_M, frictionloss_nm)

    key = (spec.model_dump_json(), float(k_n_per_m), np.asarray(path.q, dtype=float).tobytes(),
           np.asarray(frictionloss_nm, dtype=float).tobytes(), M is None)
    return _memo(_TURN_CACHE, key, make)


def joint_frictionloss_nm(spec, robot_model, required: bool = True) -> np.ndarray | None:
    """(dof,) joint friction losses: the robot model's (e.g. robosuite's MJCF), else the YAML's.

    Neither: a ValueError naming the field, or None when ``required`` is False (the caller reports the fallback).
    """
    get = getattr(robot_model, "joint_frictionloss_nm", None)
    if callable(get):
        f = np.asarray(get(), dtype=float)
    elif getattr(spec, "joint_frictionloss_nm", None) is not None:
        f = np.asarray(spec.joint_frictionloss_nm, dtype=float)
    elif not required:
        return None
    else:
        raise ValueError(
            f"robot '{spec.name}' ({spec.model}): the physical deviation model needs its joint friction; its robot "
            f"model has no joint_frictionloss_nm() and its YAML no 'joint_frictionloss_nm: [...]' (N·m per joint): "
            f"add the field, or use --realization paper"
        )
    dof = len(getattr(robot_model, "joint_names", f))
    if f.shape != (dof,) or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError(f"robot '{spec.name}': joint_frictionloss_nm {f.tolist()} must be {dof} finite values >= 0")
    return f


def physical_realization(
    k_n_per_m: float,
    repeatability_m: float,
    localization_m: float,
    radial_clearance_m: float,
    trail_m: np.ndarray,
    k_ref_n_per_m: float,
    fit: Fit | None = None,
    axial_friction_n: np.ndarray | None = None,
    tilt_friction_nm: np.ndarray | None = None,
    tilt_rad: float = 0.0,
    moving_lag_m: np.ndarray | None = None,
    mouth_offset_per_m: np.ndarray | None = None,
    slide_off_m: np.ndarray | None = None,
) -> Realization:
    """The ``physical`` model of one robot (module docstring) from its figures, per path point (n,).

    ``trail_m`` (n, 2) or (n,): the tip's lateral lag behind each command that joint friction leaves (the
    stick-slip's, across the axis in the fit's lateral frame; lengths only for a round fit); ``fit`` None: every
    point is in the fit and nothing stalls (the bare lateral model); ``axial_friction_n`` (n,) the friction force
    along the fit's axis, ``tilt_friction_nm`` (n,) the friction moment that tilts the tool going in, ``tilt_rad`` the
    tilt the tool trails with as it goes in (at the assembled posture); ``moving_lag_m`` (n, 2) where the moving joints' friction
    holds the tip across the fit's axis (the fit's lateral frame; read at the ``ledges``' points only);
    ``mouth_offset_per_m`` (n, 2): where the tool's trailing tilt puts its section a metre above the tip,
    across the axis (the fit's lateral frame; m per m), so that at depth ℓ the section at the mouth sits
    ℓ times that off the tip (:func:`tilted_fit_distance_m`; None: the tool held straight); ``slide_off_m``
    (n, 2): where the tip slides to on landing on a ledge (read at the ledges' points; :mod:`agile_core.slide_off`;
    None: it stays where it lands).
    """
    trail_xy = np.asarray(trail_m, dtype=float)
    if trail_xy.ndim == 1:  # lengths only (a round fit: the direction does not matter)
        trail_xy = np.column_stack([trail_xy, np.zeros(len(trail_xy))])
    trail = np.linalg.norm(trail_xy, axis=1)  # (n,)
    n = len(trail)
    s_rep = float(sigma_from_repeatability_m(repeatability_m))
    sigma = float(np.hypot(localization_m, s_rep))
    if fit is not None and mouth_offset_per_m is not None:
        lateral = np.zeros(n)  # the tilted tool's lens below, at the depth the tip reaches
    else:
        lateral = k_n_per_m * expected_interference_offset_m(trail, sigma, radial_clearance_m)
    sources = {"localization_sigma_mm": localization_m * 1e3, "repeatability_sigma_mm": s_rep * 1e3,
               "trail_mm": trail * 1e3, "trail_xy_mm": trail_xy * 1e3, "lateral_sigma_mm": np.full(n, sigma * 1e3),
               "radial_clearance_mm": radial_clearance_m * 1e3, "lateral_force_n": lateral}
    force = lateral
    if fit is not None:
        k_rot = k_n_per_m * ROT_LEVER_M**2
        F_a = np.zeros(n) if axial_friction_n is None else np.asarray(axial_friction_n, dtype=float)
        tau = np.zeros(n) if tilt_friction_nm is None else np.asarray(tilt_friction_nm, dtype=float)
        # two-point contact from the depth where the bore no longer admits the trailing tilt
        onset = fit.diametral_clearance_m / tilt_rad if tilt_rad > 0 else np.inf
        depth, axial, free = stall(fit, k_n_per_m, F_a, tau, onset, k_rot)  # (n,) each
        if mouth_offset_per_m is not None:
            # A tilted tool meets the wall with its section at the mouth too: the tip's room is a lens.
            tilt_xy = np.asarray(mouth_offset_per_m, dtype=float)  # (n, 2)
            mouth = np.clip(depth, 0.0, None)[:, None] * tilt_xy  # (n, 2) m at the tip's depth
            lateral = k_n_per_m * expected_tilted_interference_m(trail_xy, sigma, mouth, radial_clearance_m)
            sources.update({"mouth_offset_per_m": tilt_xy, "lateral_force_n": lateral})
        lateral = np.where(np.asarray(fit.depth_m, dtype=float) > 0, lateral, 0.0)  # no contact above the mouth
        if fit.region is not None and fit.depth_m[-1] > 0:
            # At the hold, the measured free region at the height the part holds the tip (its error along
            # the axis moves the command's end; friction or a stall may stop the tip short of it).
            zn, zw = _hermite_normal()
            depth_z, _ = stall_depths(fit, k_n_per_m, float(F_a[-1]), float(tau[-1]), onset, k_rot,
                                      fit.engaged_m + sigma * zn)
            lateral = lateral.copy()
            lateral[-1] = k_n_per_m * fit.region.mean_interference_m(trail_xy[-1], sigma,
                                                                     fit.engaged_m - depth_z, zw)
        # The part's error along the axis: a part that sits closer than measured meets the object early.
        gap = fit.engaged_m + fit.seat_gap_m - np.clip(np.asarray(fit.depth_m, dtype=float), 0.0, fit.engaged_m)
        seat = expected_seat_force_n(k_n_per_m, sigma, gap, axial)
        force = np.hypot(lateral, seat)  # perpendicular components
        short = fit.engaged_m - depth[-1]
        success = success_probability(fit, k_n_per_m, float(F_a[-1]), float(tau[-1]), onset, k_rot, sigma)
        sources["stall_success"] = success
        caught = None
        if fit.ledges is not None and len(fit.ledges.path_index) and moving_lag_m is not None:
            # On the way in the lag is the moving joints' (``moving_lag_m``: the stick-slip's, no dead-band
            # state); the part's error and the repeatability spread the offset. A caught object is no assembly (a lateral error,
            # independent of the axial one that decides the stall).
            lag = np.asarray(moving_lag_m, dtype=float)
            caught = fit.ledges.caught_share(lag, sigma, slide_off_m)
            success *= 1.0 - float(caught[-1])
            sources.update({"moving_lag_xy_mm": lag * 1e3, "caught_share": caught})
            if slide_off_m is not None:
                sources["slide_off_xy_mm"] = np.asarray(slide_off_m, dtype=float) * 1e3
        # Stopped off its path by each point: caught on the way in, and by the end also jammed short of the seat.
        fail = np.zeros(n) if caught is None else caught.copy()
        fail[-1] = 1.0 - success
        sources.update({"lateral_force_n": lateral, "axial_force_n": axial, "axial_friction_n": F_a,
                        "stall_onset_m": onset,
                        "seat_gap_m": gap, "seat_force_n": seat,
                        "tilt_friction_nm": tau, "tilt_rad": float(tilt_rad),
                        "bore_tilt_rad": fit.diametral_clearance_m / fit.engaged_m, "fit": fit,
                        "stall_short_mm": float(short * 1e3),
                        # how far short of where it would stop without the jam the tip stays (m)
                        "stall_lag_m": np.maximum(0.0, free - depth),
                        "predicted_success": success})
    sources["hold_force_n"] = force
    return Realization(np.full(n, float(k_n_per_m)), force / k_n_per_m, force / k_ref_n_per_m, sources,
                       fail_share=None if fit is None else fail)


def reference_dx_m(model: str, clearance_m: float, localization_m: float = 0.0, seat_gap_m: float = np.inf) -> float:
    """Δx (m) of the cell's reference robot under ``model``: the cell's mean stiffness ``k_ref``, an ISO 9283
    repeatability equal to the task's diametral clearance ``c``, no joint friction, in this cell.

    ``paper``: ``c`` (eqs. 4-6 with ``k = k_ref``); ``physical``: its hold force at the assembled pose over
    ``k_ref``: on the wall ``E[max(0, |e| − c/2)]`` with ``σ = hypot(σ_loc, c / RP_PER_SIGMA)``, in quadrature
    with the seat's ``E[max(0, z − g)]`` for the task's seat gap ``g`` (inf: no seat; the disk of ``c/2`` also
    where the hold has a measured ``Fit.region``: the reference is compared along the whole path); ``configuration``:
    ``c + σ_loc`` (its error at the home posture plus the cell's). What ``threshold`` compares robots with by
    default.
    """
    model = canonical_model(model)
    c = float(clearance_m)
    if model == "paper":
        return c
    if model == "configuration":
        return c + float(localization_m)
    sigma = float(np.hypot(localization_m, sigma_from_repeatability_m(c)))
    wall = float(expected_interference_offset_m(0.0, sigma, 0.5 * c)[0])
    return float(np.hypot(wall, expected_seat_force_n(1.0, sigma, np.array([seat_gap_m]))[0]))


def canonical_model(model: str) -> str:
    """The model's name with old aliases resolved, or ValueError listing the choices."""
    model = ALIASES.get(model, model)
    if model not in MODELS:
        raise ValueError(f"unknown realization model '{model}'; available: {', '.join(MODELS)} (static = paper)")
    return model


def realize_details(
    candidates_specs: Sequence,
    robot_paths: Sequence,
    robot_models: Sequence,
    model: str = DEFAULT_MODEL,
    direction_world: np.ndarray | None = None,
    localization_m: float = 0.0,
    clearance_m: float | None = None,
    fit: Fit | None = None,
) -> list[Realization]:
    """Like :func:`realize`, with the stiffness, error and sources behind each dx.

    ``fit`` (``physical`` only): the commanded depth of every path point in the fit; contact forces only
    inside it, and the stall balance. None: every point counts as in the fit and nothing stalls.
    """
    if not (np.isfinite(localization_m) and localization_m >= 0):
        raise ValueError(f"localization error must be a finite length >= 0 m, got {localization_m!r}")
    model = canonical_model(model)
    specs = list(candidates_specs)
    if not specs:
        return []
    needs_models = model in ("configuration", "physical")
    if len(robot_paths) != len(specs) or (needs_models and len(robot_models) != len(specs)):
        raise ValueError(
            f"{len(specs)} robot specs but {len(robot_paths)} paths and {len(robot_models)} models; pass one per robot"
        )
    if model == "physical" and not (clearance_m is not None and np.isfinite(clearance_m) and clearance_m >= 0):
        raise ValueError(f"the physical model needs the task's diametral clearance (>= 0 m), got {clearance_m!r}")
    if fit is not None and not (np.isfinite(fit.engaged_m) and fit.engaged_m > 0):
        fit = None  # a path that never enters the part (depth <= 0 at its end): no fit to stall in
    k = np.array([s.stiffness_n_per_m for s in specs], dtype=float)
    x = np.array([s.repeatability_mm for s in specs], dtype=float) * 1e-3
    k_ref = float(k.mean())
    d_given = None if direction_world is None else np.asarray(direction_world, dtype=float)

    out: list[Realization] = []
    for i, spec in enumerate(specs):
        path = robot_paths[i]
        n = len(path.q) if path is not None else (len(d_given) if d_given is not None else None)
        if n is None:
            raise ValueError(f"robot '{spec.name}': no path and no direction_world, so the number of points is unknown")
        if model == "paper":
            dx = force_normalized_dx_m(k, x + localization_m)[i]
            out.append(Realization(np.full(n, k[i]), np.full(n, x[i] + localization_m), np.full(n, dx),
                                   {"repeatability_mm": x[i] * 1e3, "localization_mm": localization_m * 1e3}))
            continue
        if path is None:
            raise ValueError(f"robot '{spec.name}': the {model} model needs the robot's solved path")
        rm = robot_models[i]
        if model == "physical" and fit is not None and fit.axis_world is not None:
            # In the fit the bore sets the directions: across it and along it, whatever the last small motion was.
            d = np.broadcast_to(_unit(np.asarray(fit.axis_world, dtype=float), "fit axis"), (n, 3))
        elif d_given is not None:
            if d_given.shape not in ((n, 3), (3,)):
                raise ValueError(f"direction_world has shape {d_given.shape}; expected ({n}, 3) or (3,)")
            d = np.broadcast_to(_unit(d_given, "direction_world"), (n, 3))
        else:
            d = motion_directions(path.T_world_object[:, :3, 3], path.T_world_flange[:, :3, 2])
        J = np.stack([rm.jacobian_world(qk) for qk in path.q])  # (n, 6, dof)
        if model == "physical":
            c_r = 0.5 * float(clearance_m or 0.0)  # checked above
            f = joint_frictionloss_nm(spec, rm, required=False)
            if f is None:  # the documented fallback: no friction term, said in the robot's reasons
                r = physical_realization(k[i], x[i], localization_m, c_r, np.zeros(n), k_ref, fit=fit)
                r.sources["note"] = NO_FRICTION_NOTE
            else:
                J_tip = tip_jacobian(J, path.T_world_object[:, :3, 3] - path.T_world_flange[:, :3, 3])
                M = _path_inertia(rm, spec, path)  # (n, dof, dof) or None
                # Along the fit's axis the friction's dead band is the stall's F_a.
                F_a = friction_terms(J_tip, f, d[:, None, :], M)[:, 0]  # (n,) N
                # Where the tip and tool trail each command: the controller's stick-slip along the solved path
                # (joints the path barely turns stick, agile_core.stick_slip). Across the axis its lag is the
                # tip's lateral error from the joints' friction, at the hold too: where in their dead band the
                # joints stop is where the path left them. The rotational spring balances the friction moment
                # at the tilt (k_r θ); a bore that holds the tilt lower must supply what the spring then no
                # longer does, against the same moment (stall()).
                lag_ss, turn = _tool_turn(rm, spec, path, f, k[i], M)  # (n, 3) m, (n, 3) rad
                tilt = np.linalg.norm(turn - np.sum(turn * d, axis=1, keepdims=True) * d, axis=1)  # (n,)
                tilt_nm = k[i] * ROT_LEVER_M**2 * tilt
                # The lag across the axis, in the fit's lateral frame (part x, y); the tool's axis turned by
                # ω puts the section h above the tip at −h (ω × d) from it.
                lateral_axes = (np.asarray(fit.lateral_axes_world, dtype=float)[None]
                                if fit is not None and fit.lateral_axes_world is not None else lateral_basis(d))
                lateral_axes = np.broadcast_to(lateral_axes, (n, 2, 3))
                trail = np.einsum("nj,nij->ni", lag_ss, lateral_axes)  # (n, 2)
                mouth_per_m = -np.einsum("nj,nij->ni", np.cross(turn, d), lateral_axes)  # (n, 2)
                lag = slide = None
                if fit is not None and fit.ledges is not None and len(fit.ledges.path_index):
                    # the lag while the tip moves, at the ledges' points (each the end of the segment that
                    # reaches its ledge; nan elsewhere), and how far the tip slides off a ledge it lands on
                    at = np.unique(fit.ledges.path_index)
                    lag = np.full((n, 2), np.nan)
                    lag[at] = trail[at]
                    slide = _slide_off(fit, J_tip, M, k[i], at, lateral_axes[0])
                r = physical_realization(k[i], x[i], localization_m, c_r, trail, k_ref,
                                         fit=fit, axial_friction_n=F_a, tilt_friction_nm=tilt_nm,
                                         tilt_rad=float(tilt[-1]), moving_lag_m=lag,
                                         mouth_offset_per_m=mouth_per_m, slide_off_m=slide)
                if "stall_lag_m" in r.sources:  # a jammed tip stays back, out of the part, while the path goes on
                    r.offset_m = -r.sources["stall_lag_m"][:, None] * d
                    if r.sources["stall_success"] <= 1.0 - JAM_NOTE_SHARE:
                        r.sources["note"] = jam_note(r.sources)
                    caught = r.sources.get("caught_share")
                    if caught is not None and caught[-1] >= JAM_NOTE_SHARE and fit and fit.ledges:
                        note = catch_note(r.sources, fit.ledges)
                        r.sources["note"] = "; ".join(x for x in (r.sources.get("note"), note) if x)
                if M is None and J.shape[2] > 6:
                    r.sources["note"] = "; ".join(x for x in (r.sources.get("note"), NO_INERTIA_NOTE) if x)
                elif M is None and lag is not None:
                    r.sources["note"] = "; ".join(x for x in (r.sources.get("note"), NO_SLIDE_NOTE) if x)
            out.append(r)
            continue
        T_ref = rm.fk(rm.q_home)
        joint = calibrate_joint_model(rm.jacobian_world(rm.q_home)[:3], T_ref[:3, 2], k[i], x[i])
        r = configuration_realization(J[:, :3], d, joint, k_ref)
        if localization_m:
            # The part's measured pose is off by the same error for every robot; it adds to the robot's own.
            err = r.error_m + localization_m
            r = Realization(r.stiffness_n_per_m, err, r.stiffness_n_per_m * err / k_ref)
        out.append(r)
    return out


def realize(
    candidates_specs: Sequence,
    robot_paths: Sequence,
    robot_models: Sequence,
    model: str = DEFAULT_MODEL,
    direction_world: np.ndarray | None = None,
    localization_m: float = 0.0,
    clearance_m: float | None = None,
    fit: Fit | None = None,
) -> list[np.ndarray]:
    """Per robot, (n,) dx_m along its path.

    ``candidates_specs``: RobotSpec per robot; ``robot_paths``: RobotPath per
    robot (may be None for ``paper``); ``robot_models``: objects with
    ``jacobian_world(q)``, ``fk(q)`` and ``q_home`` (``configuration``), and
    ``joint_frictionloss_nm()`` (``physical``, else the YAML field);
    ``direction_world``: (n, 3) or (3,) direction of motion / insertion axis,
    default from each path's object positions; ``localization_m``: the cell's
    part-localization error (1 σ per axis); ``clearance_m``: the task's
    diametral clearance (``physical``); ``fit``: the path's depth in the fit (``physical``).
    """
    return [r.dx_m for r in realize_details(candidates_specs, robot_paths, robot_models, model, direction_world,
                                            localization_m, clearance_m, fit)]


def _robot_rng(name: str) -> np.random.Generator:
    return np.random.default_rng([OUTCOME_SEED, zlib.crc32(name.encode())])


def _draws_3d(rng: np.random.Generator, n_samples: int) -> np.ndarray:
    """(S, 3) standard normal draws: two across the fit's axis, then one along it (read-only)."""
    d = np.column_stack([rng.standard_normal((n_samples, 2)), rng.standard_normal(n_samples)])
    d.flags.writeable = False
    return d


@lru_cache(maxsize=8)
def _shared_draws(n_samples: int) -> np.ndarray:
    """(S, 3) the draws every robot shares: the localization error (cached)."""
    return _draws_3d(np.random.default_rng(OUTCOME_SEED), n_samples)


@lru_cache(maxsize=256)
def _own_draws(name: str, n_samples: int) -> np.ndarray:
    """(S, 3) one robot's own draws (its repeatability offset; cached per name)."""
    return _draws_3d(_robot_rng(name), n_samples)


def hold_force_n(r: Realization, lateral_error_m: np.ndarray, axial_error_m: np.ndarray,
                 approach_error_m: np.ndarray | None = None) -> np.ndarray:
    """The ``physical`` model's hold force (N) at the assembled pose for given part errors, (S,) each.

    ``lateral_error_m`` (S, 2): the tip's error across the fit's axis (part error, repeatability offset and
    friction trail) in the fit's lateral frame (``Fit.lateral_axes_world``); ``axial_error_m`` (S,): how much
    closer than measured the part sits along the axis. Wall: ``k · d`` with ``d`` the distance to where the
    part lets the object be at the height the tip stops at (``Fit.region``; a round fit: ``max(0, |e| − c_r)``,
    or the tilted tool's lens at that depth, :func:`tilted_fit_distance_m`);
    seat: the stall's push or the spring's push on a part met early, the larger (:func:`expected_seat_force_n`
    is its mean); perpendicular, so in quadrature. ``inf``: a predicted jam, or with ``approach_error_m``
    (S, 2) -- the part's and the robot's lateral error without the friction's lag -- an object that
    catches on a ledge of the fit on its way in (``Fit.ledges``, the lag of the moving joints added).
    """
    src = r.sources
    k = float(r.stiffness_n_per_m[-1])
    e = np.asarray(lateral_error_m, dtype=float)
    c_r = src["radial_clearance_mm"] * 1e-3
    lateral = k * np.maximum(0.0, np.linalg.norm(e, axis=1) - c_r)  # a round fit
    fit = src.get("fit")
    if fit is None:
        return lateral
    z = np.asarray(axial_error_m, dtype=float)
    # The command ends z deeper in the true part: the stall balance at that command (a jam on some parts only).
    depth, push = stall_depths(fit, k, float(src["axial_friction_n"][-1]), float(src["tilt_friction_nm"][-1]),
                               src["stall_onset_m"], k * ROT_LEVER_M**2, fit.engaged_m + z)
    if fit.region is not None:
        lateral = k * fit.region.interference_m(e, fit.engaged_m - depth)
    elif "mouth_offset_per_m" in src:  # the tilted tool's lens at the depth the tip stops at
        lateral = k * tilted_fit_distance_m(e, depth[:, None] * src["mouth_offset_per_m"][-1], c_r)
    axial = np.where(push > 0, push, k * np.maximum(0.0, z - src["seat_gap_m"][-1]))  # stuck, or on the seat
    # A part it does not assemble is no outcome to win with (the physics: success first).
    ok = fit.engaged_m - depth <= fit.success_tolerance_m
    if approach_error_m is not None and "moving_lag_xy_mm" in src:
        lag = src["moving_lag_xy_mm"] * 1e-3
        slide = src.get("slide_off_xy_mm")
        ok &= fit.ledges.first_caught(lag, approach_error_m, None if slide is None else slide * 1e-3) >= len(lag)
    return np.where(ok, np.hypot(lateral, axial), np.inf)


@lru_cache(maxsize=256)
def _unit_rayleigh(name: str) -> np.ndarray:
    """(S,) |z| of one robot's own draws across the axis (:func:`_own_draws`; read-only, cached per name)."""
    r = np.linalg.norm(_own_draws(name, N_OUTCOME_SAMPLES)[:, :2], axis=1)
    r.flags.writeable = False
    return r


def outcome_samples(names: Sequence[str], realizations: Sequence[Realization], model: str,
                    n_samples: int = N_OUTCOME_SAMPLES) -> dict[str, np.ndarray]:
    """Per robot, (S,) predicted hold force (N) on S parts at the path's last point (the assembled pose).

    ``physical``: the error of draw s is the shared localization error and the
    robot's own repeatability offset (independent per robot), in 3-D, plus the
    friction trail across the axis (along the path's last motion, the same for
    every robot); :func:`hold_force_n` turns it into the force on the wall and
    the seat, ``inf`` for a robot predicted to jam (it assembles no part). Other
    models: ``F · |z|`` with ``F = k_ref · dx`` at the last point and the robot's
    own 2-D standard normal ``z`` (its positioning error along the path).
    Deterministic: fixed seeds (the shared stream and one per robot name).
    """
    model = canonical_model(model)
    shared = _shared_draws(n_samples)
    out = {}
    for name, r in zip(names, realizations):
        own = _own_draws(name, n_samples)
        if model == "physical":
            src = r.sources
            e = src["localization_sigma_mm"] * 1e-3 * shared + src["repeatability_sigma_mm"] * 1e-3 * own  # (S, 3)
            # the friction's lateral lag where the path left the joints (the stick-slip's, deterministic)
            out[name] = hold_force_n(r, e[:, :2] + src["trail_xy_mm"][-1] * 1e-3, e[:, 2], e[:, :2])
        else:
            F = float(r.stiffness_n_per_m[-1] * r.error_m[-1])
            out[name] = F * np.linalg.norm(own[:, :2], axis=1)
    return out


def best_outcome_probability(samples: np.ndarray, tie: float = 0.0) -> np.ndarray:
    """(R, S) predicted outcomes (lower is better) -> (R,) share of draws in which each is the best.

    Outcomes within ``tie`` of a draw's best share that draw equally. Sums to 1.
    """
    X = np.asarray(samples, dtype=float)
    X = X[:, np.isfinite(X).any(axis=0)]  # draws no robot succeeds in decide nothing (as in the physics)
    if X.shape[1] == 0:
        return np.full(len(X), 1.0 / max(1, len(X)))
    best = X <= X.min(axis=0, keepdims=True) + tie  # (R, S)
    return (best / best.sum(axis=0, keepdims=True)).mean(axis=1)


def order_consistent(probability: np.ndarray, scores: np.ndarray) -> np.ndarray:
    """The closest (least squares) probabilities that follow the score order (lower score -> not lower probability).

    Equal scores get equal probabilities; the sum is kept (isotonic regression, pool-adjacent-violators).
    """
    p = np.asarray(probability, dtype=float)
    g = np.asarray(scores, dtype=float)
    order = np.argsort(g, kind="stable")
    # Blocks: first pool equal scores, then merge adjacent blocks while a later one is more probable.
    blocks: list[list] = []  # [sum, count, members]
    for idx in order:
        if blocks and np.isclose(g[idx], g[blocks[-1][2][-1]], rtol=1e-12, atol=0.0):
            blocks[-1][0] += p[idx]
            blocks[-1][1] += 1
            blocks[-1][2].append(idx)
        else:
            blocks.append([p[idx], 1, [idx]])
    merged: list[list] = []
    for b in blocks:
        merged.append(b)
        while len(merged) > 1 and merged[-1][0] / merged[-1][1] > merged[-2][0] / merged[-2][1]:
            top = merged.pop()
            merged[-1] = [merged[-1][0] + top[0], merged[-1][1] + top[1], merged[-1][2] + top[2]]
    out = np.empty_like(p)
    for total, count, members in merged:
        out[members] = total / count
    return out


def probability_of_best(names: Sequence[str], scores: np.ndarray, dx_last_m: np.ndarray,
                        samples: dict | None = None) -> np.ndarray:
    """(R,) probability that each robot gives the best outcome, consistent with the score order.

    Counted on the deviation model's ``samples`` (per name, (S,) predicted hold force in N, common random
    numbers; ties within :data:`TIE_N` share a draw) when every robot has them; otherwise on ``dx · |z|``
    with each robot's own 2-D standard normal ``z`` (the paper's model: independent positioning errors of
    scale Δx). Then made to follow the scores (:func:`order_consistent`): equal scores, equal probabilities.
    """
    names = list(names)
    if not names:
        return np.zeros(0)
    if samples is not None and all(n in samples for n in names):
        X, tie = np.stack([np.asarray(samples[n], dtype=float) for n in names]), TIE_N
    else:
        X = np.stack([float(d) * _unit_rayleigh(n) for n, d in zip(names, dx_last_m)])
        tie = 0.0
    return order_consistent(best_outcome_probability(X, tie), np.asarray(scores, dtype=float))

"""Robot-specific realization of a path: what each robot does to it, as a force-normalized deviation.

Pure math, no I/O. Three models (``MODELS``); the default is ``physical``.

``paper`` (eqs. 4-6 of the paper; ``static`` is the old name): ``F_i = k_i x_i``,
``k_ref = mean_i k_i``, ``dx_i = F_i / k_ref`` with the catalogue stiffness
``k_i`` and repeatability ``x_i``; constant along the path, no localization.

``physical`` (default): the expected force with which the part pushes the
held object off its commanded pose in the fit -- the quantity the physics
check measures -- from every error source the physics has, force-normalized
like the paper: ``dx_i(t) = F_i(t) / k_ref`` with

    F_i(t) = k_i · E[max(0, |e_i| − c_r)],   e_i ~ N(0, s_i(t)² I₂)  (lateral to the motion)
    s_i(t)² = σ_loc² + σ_rep,i² + (e_f,i(t) / 2)²

* ``σ_loc`` (m): the cell's part-localization error, 1 σ per axis, one value
  for every robot (:data:`DEFAULT_LOCALIZATION_MM`, ``Cell(localization_mm=)``);
* ``σ_rep,i = r_i / RP_PER_SIGMA`` (m): the robot's ISO 9283 pose repeatability
  ``±r_i`` as the per-axis σ of an isotropic Gaussian (``RP = mean + 3 std`` of
  a Maxwell distance, ``RP_PER_SIGMA ≈ 3.616``);
* ``e_f,i(t) = F_f,i(t) / k_i`` (m): the tracking error joint friction leaves
  under a stiffness ``k_i`` (the dead band of an impedance controller):
  ``F_f(u) = Σ_j f_j |(J⁺ [u; 0])_j|`` is the tip force needed to move the tip
  along a lateral unit vector ``u`` with the orientation held against the
  Coulomb friction losses ``f_j`` (N·m) of the joints (virtual work of the
  least-norm joint motion), averaged over two lateral directions; ``J`` is the
  (6, dof) Jacobian of the object tip at the posture ``q(t)`` of the robot's
  solved path (the configuration enters here). Where in its band the friction
  leaves the tip is unknown: a Gaussian of σ = half the band per axis;
* ``c_r`` (m): the task's radial clearance (half the diametral one);
* ``E[max(0, R − c)] = s √(2π) Φ(−c/s)`` for a Rayleigh ``R`` of scale ``s``.

``f_j`` comes from the robot model's ``joint_frictionloss_nm()`` (robosuite:
its MJCF, as robosuite simulates it) or the YAML's ``joint_frictionloss_nm``;
a robot with neither is an error naming the field. Nothing is fitted: every
figure is a catalogue value, a cell setting or read from the robot model.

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
(common random numbers, as in the physics check) and each robot's
repeatability independent, gives every robot's predicted hold force per draw; the share of
draws in which a robot's force is the lowest is the probability that it gives
the best outcome (:func:`best_outcome_probability`).
"""

from __future__ import annotations

import zlib
from functools import lru_cache
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.special import ndtr

MODELS = ("physical", "paper", "configuration")
ALIASES = {"static": "paper"}  # the paper model's old name
DEFAULT_MODEL = "physical"
DEFAULT_LOCALIZATION_MM = 0.3  # the cell's part-localization error, 1 sigma per axis (a structured-light camera)

# ISO 9283 pose repeatability RP = mean(l) + 3 std(l), l ~ chi(3) * sigma: RP / sigma.
CHI3_MEAN = 2.0 * np.sqrt(2.0 / np.pi)
CHI3_STD = np.sqrt(3.0 - CHI3_MEAN**2)
RP_PER_SIGMA = CHI3_MEAN + 3.0 * CHI3_STD  # ≈ 3.616

N_OUTCOME_SAMPLES = 4000
OUTCOME_SEED = 20261215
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


def expected_interference_m(sigma_m, radial_clearance_m) -> np.ndarray:
    """``E[max(0, |e| − c)]`` for a 2-D ``e ~ N(0, σ² I₂)`` (|e| Rayleigh): ``σ √(2π) Φ(−c/σ)``, broadcast."""
    sigma = np.maximum(np.asarray(sigma_m, dtype=float), 1e-300)
    c = np.asarray(radial_clearance_m, dtype=float)
    return sigma * np.sqrt(2.0 * np.pi) * ndtr(-c / sigma)


def lateral_basis(direction: np.ndarray) -> np.ndarray:
    """(n, 3) unit directions -> (n, 2, 3) two orthonormal vectors perpendicular to each."""
    d = np.asarray(direction, dtype=float)
    helper = np.where(np.abs(d[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))  # (n, 3)
    u1 = np.cross(d, helper)
    u1 /= np.linalg.norm(u1, axis=1, keepdims=True)
    u2 = np.cross(d, u1)
    return np.stack([u1, u2], axis=1)


def tip_jacobian(J_flange: np.ndarray, r_flange_tip_world_m: np.ndarray) -> np.ndarray:
    """(n, 6, dof) flange Jacobians (linear rows first) -> (n, 6, dof) of a point offset by (n, 3) from the flange."""
    J = np.array(J_flange, dtype=float)
    r = np.asarray(r_flange_tip_world_m, dtype=float)
    # v_tip = v_flange + ω × r = v_flange − r × ω
    J[:, :3] -= np.cross(r[:, :, None], J[:, 3:], axis=1)
    return J


def friction_force_n(J_tip: np.ndarray, frictionloss_nm: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Tip force (N) that joint Coulomb friction resists, per point, averaged over k unit directions.

    J_tip (n, 6, dof), frictionloss (dof,) N·m, directions (n, k, 3) ->
    (n,) mean over k of ``Σ_j f_j |(J⁺ [u; 0])_j|`` (least-norm joint motion with the orientation held).
    """
    # least-norm joint motion J⁺ [u; 0] = Jᵀ (J Jᵀ)⁻¹ [u; 0] (J has full row rank away from singularities)
    JJt = J_tip @ np.swapaxes(J_tip, 1, 2) + 1e-12 * np.eye(6)  # (n, 6, 6)
    rhs = np.zeros((len(J_tip), 6, directions.shape[1]))
    rhs[:, :3, :] = np.swapaxes(directions, 1, 2)
    qdot = np.swapaxes(np.swapaxes(J_tip, 1, 2) @ np.linalg.solve(JJt, rhs), 1, 2)  # (n, k, dof)
    return (np.abs(qdot) @ np.asarray(frictionloss_nm, dtype=float)).mean(axis=1)


NO_FRICTION_NOTE = ("no joint friction figures (robot model without joint_frictionloss_nm(), YAML without "
                    "'joint_frictionloss_nm: [...]' N·m per joint): the physical Δx counts no friction tracking error")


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
    friction_force_n_: np.ndarray,
    k_ref_n_per_m: float,
) -> Realization:
    """The ``physical`` model of one robot (module docstring) from its figures; (n,) friction force per point."""
    F_f = np.asarray(friction_force_n_, dtype=float)
    e_f = F_f / k_n_per_m  # (n,) friction dead band
    s_rep = float(sigma_from_repeatability_m(repeatability_m))
    sigma = np.sqrt(localization_m**2 + s_rep**2 + (0.5 * e_f) ** 2)  # (n,)
    interference = expected_interference_m(sigma, radial_clearance_m)
    force = k_n_per_m * interference
    return Realization(
        np.full(len(F_f), float(k_n_per_m)), interference, force / k_ref_n_per_m,
        {"localization_sigma_mm": localization_m * 1e3, "repeatability_sigma_mm": s_rep * 1e3,
         "friction_force_n": F_f, "tracking_error_mm": e_f * 1e3, "lateral_sigma_mm": sigma * 1e3,
         "radial_clearance_mm": radial_clearance_m * 1e3, "hold_force_n": force},
    )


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
) -> list[Realization]:
    """Like :func:`realize`, with the stiffness, error and sources behind each dx."""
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
        if d_given is not None:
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
                r = physical_realization(k[i], x[i], localization_m, c_r, np.zeros(n), k_ref)
                r.sources["note"] = NO_FRICTION_NOTE
            else:
                J_tip = tip_jacobian(J, path.T_world_object[:, :3, 3] - path.T_world_flange[:, :3, 3])
                r = physical_realization(k[i], x[i], localization_m, c_r,
                                         friction_force_n(J_tip, f, lateral_basis(d)), k_ref)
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
) -> list[np.ndarray]:
    """Per robot, (n,) dx_m along its path.

    ``candidates_specs``: RobotSpec per robot; ``robot_paths``: RobotPath per
    robot (may be None for ``paper``); ``robot_models``: objects with
    ``jacobian_world(q)``, ``fk(q)`` and ``q_home`` (``configuration``), and
    ``joint_frictionloss_nm()`` (``physical``, else the YAML field);
    ``direction_world``: (n, 3) or (3,) direction of motion / insertion axis,
    default from each path's object positions; ``localization_m``: the cell's
    part-localization error (1 σ per axis); ``clearance_m``: the task's
    diametral clearance (``physical``).
    """
    return [r.dx_m for r in realize_details(candidates_specs, robot_paths, robot_models, model, direction_world,
                                            localization_m, clearance_m)]


def _robot_rng(name: str) -> np.random.Generator:
    return np.random.default_rng([OUTCOME_SEED, zlib.crc32(name.encode())])


@lru_cache(maxsize=8)
def _shared_draws(n_samples: int) -> np.ndarray:
    """(2, S, 2) the draws every robot shares: localization, friction-offset direction (read-only, cached)."""
    d = np.random.default_rng(OUTCOME_SEED).standard_normal((2, n_samples, 2))
    d.flags.writeable = False
    return d


@lru_cache(maxsize=256)
def _own_draws(name: str, n_samples: int) -> np.ndarray:
    """(1, S, 2) one robot's own draws (its repeatability offset; read-only, cached per name)."""
    d = _robot_rng(name).standard_normal((1, n_samples, 2))
    d.flags.writeable = False
    return d


@lru_cache(maxsize=256)
def _unit_rayleigh(name: str) -> np.ndarray:
    """(S,) |z| of one robot's own 2-D standard normal draws (read-only, cached per name)."""
    r = np.linalg.norm(_robot_rng(name).standard_normal((N_OUTCOME_SAMPLES, 2)), axis=1)
    r.flags.writeable = False
    return r


def outcome_samples(names: Sequence[str], realizations: Sequence[Realization], model: str,
                    n_samples: int = N_OUTCOME_SAMPLES) -> dict[str, np.ndarray]:
    """Per robot, (S,) predicted hold force (N) on S parts at the path's last point (the assembled pose).

    ``physical``: the lateral error of draw s is the shared localization error,
    the robot's own repeatability offset (independent per robot) and its
    friction offset (its own dead band along a direction shared by every
    robot, the path being the same), and the force ``k · max(0, |e| − c_r)``. Other
    models: ``F · |z|`` with ``F = k_ref · dx`` at the last point and the robot's
    own 2-D standard normal ``z`` (its positioning error along the path).
    Deterministic: fixed seeds (the shared stream and one per robot name).
    """
    model = canonical_model(model)
    shared, shared_path = _shared_draws(n_samples)
    out = {}
    for name, r in zip(names, realizations):
        own = _own_draws(name, n_samples)
        if model == "physical":
            src = r.sources
            loc = src["localization_sigma_mm"] * 1e-3
            rep = src["repeatability_sigma_mm"] * 1e-3
            fric = 0.5 * src["tracking_error_mm"][-1] * 1e-3
            # The friction offset lags along the motion history, which is the same path for every robot: its
            # direction draw is shared, its size is the robot's own dead band.
            e = loc * shared + rep * own[0] + fric * shared_path  # (S, 2)
            c = src["radial_clearance_mm"] * 1e-3
            out[name] = r.stiffness_n_per_m[-1] * np.maximum(0.0, np.linalg.norm(e, axis=1) - c)
        else:
            F = float(r.stiffness_n_per_m[-1] * r.error_m[-1])
            out[name] = F * np.linalg.norm(own[0], axis=1)
    return out


def best_outcome_probability(samples: np.ndarray, tie: float = 0.0) -> np.ndarray:
    """(R, S) predicted outcomes (lower is better) -> (R,) share of draws in which each is the best.

    Outcomes within ``tie`` of a draw's best share that draw equally. Sums to 1.
    """
    X = np.asarray(samples, dtype=float)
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

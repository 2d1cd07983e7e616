"""Robot-specific realization of a path: how far each robot's placement error pushes.

Pure math, no I/O.

``static`` (paper eqs. 4-6): ``F_i = k_i x_i``, ``k_ref = mean_i k_i``,
``dx_i = F_i / k_ref`` with the catalogue stiffness ``k_i`` and repeatability
``x_i``; constant along the path.

``configuration`` (the paper's future work): the same three equations per path
point, with ``k_i`` and ``x_i`` along the direction of motion ``d`` from the
arm's posture. A joint-space stiffness ``K_q`` and joint repeatability
``Sigma_q`` map to the tool as

* compliance ``C_x = J K_q^-1 J^T`` (= ``(J^-T K_q J^-1)^-1`` for a square,
  regular J; this form is also defined for redundant arms), stiffness along
  d: ``k_d = 1 / (d^T C_x d)`` (a force along d, moments free);
* positioning covariance ``Sigma_x = J Sigma_q J^T``, error along d:
  ``x_d = sqrt(d^T Sigma_x d)``;

with J the translational (3, dof) flange Jacobian in world axes. ``K_q`` and
``Sigma_q`` are uniform over the joints (no per-joint data in a catalogue)
and calibrated per robot so that at its reference posture (home, d = tool
axis) ``k_d`` equals the YAML's ``stiffness_n_per_m`` and ``x_d`` its
``repeatability_mm``. With ``s = d^T J J^T d`` this gives
``F = k x sqrt(s_ref / s)``: the force from a placement error grows where the
arm can hardly move along d (stretched or near-singular postures).
``k_ref`` stays the mean catalogue stiffness so both models share one scale.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

MODELS = ("static", "configuration")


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
    """Per path point, one robot: stiffness, positioning error and dx along the motion."""

    stiffness_n_per_m: np.ndarray  # (n,)
    error_m: np.ndarray  # (n,)
    dx_m: np.ndarray  # (n,)


def configuration_realization(
    J_lin: np.ndarray, direction: np.ndarray, joint: JointModel, k_ref_n_per_m: float
) -> Realization:
    """(n, 3, dof) Jacobians, (n, 3) unit directions -> per-point k_d, x_d and dx = k_d x_d / k_ref."""
    s = np.maximum(directional_gain(J_lin, direction), 1e-18)  # (n,)
    k_d = joint.stiffness_nm_per_rad / s  # 1 / (d^T J K_q^-1 J^T d)
    x_d = joint.repeatability_rad * np.sqrt(s)  # sqrt(d^T J Sigma_q J^T d)
    return Realization(k_d, x_d, k_d * x_d / k_ref_n_per_m)


def realize_details(
    candidates_specs: Sequence,
    robot_paths: Sequence,
    robot_models: Sequence,
    model: str = "static",
    direction_world: np.ndarray | None = None,
    localization_m: float = 0.0,
) -> list[Realization]:
    """Like :func:`realize`, with the stiffness and error behind each dx."""
    if not (np.isfinite(localization_m) and localization_m >= 0):
        raise ValueError(f"localization error must be a finite length >= 0 m, got {localization_m!r}")
    if model not in MODELS:
        raise ValueError(f"unknown realization model '{model}'; available: {', '.join(MODELS)}")
    specs = list(candidates_specs)
    if not specs:
        return []
    if len(robot_paths) != len(specs) or (model == "configuration" and len(robot_models) != len(specs)):
        raise ValueError(
            f"{len(specs)} robot specs but {len(robot_paths)} paths and {len(robot_models)} models; pass one per robot"
        )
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
        if model == "static":
            dx = force_normalized_dx_m(k, x + localization_m)[i]
            out.append(Realization(np.full(n, k[i]), np.full(n, x[i] + localization_m), np.full(n, dx)))
            continue
        if path is None:
            raise ValueError(f"robot '{spec.name}': the configuration model needs the robot's solved path")
        rm = robot_models[i]
        J_lin = np.stack([rm.jacobian_world(qk)[:3] for qk in path.q])  # (n, 3, dof)
        T_ref = rm.fk(rm.q_home)
        joint = calibrate_joint_model(rm.jacobian_world(rm.q_home)[:3], T_ref[:3, 2], k[i], x[i])
        if d_given is not None:
            if d_given.shape not in ((n, 3), (3,)):
                raise ValueError(f"direction_world has shape {d_given.shape}; expected ({n}, 3) or (3,)")
            d = np.broadcast_to(_unit(d_given, "direction_world"), (n, 3))
        else:
            d = motion_directions(path.T_world_object[:, :3, 3], path.T_world_flange[:, :3, 2])
        r = configuration_realization(J_lin, d, joint, k_ref)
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
    model: str = "static",
    direction_world: np.ndarray | None = None,
    localization_m: float = 0.0,
) -> list[np.ndarray]:
    """Per robot, (n,) dx_m along its path.

    ``candidates_specs``: RobotSpec per robot; ``robot_paths``: RobotPath per
    robot (may be None for ``static``); ``robot_models``: objects with
    ``jacobian_world(q)``, ``fk(q)`` and ``q_home`` (only for
    ``configuration``); ``direction_world``: (n, 3) or (3,) direction of
    motion / contact normal, default from each path's object positions;
    ``localization_m``: error of the measured part pose (the 3D camera of the
    paper's §III-B), added to every robot's positioning error before eqs. 4-6
    (0 = the paper, which counts the robot's repeatability only).
    """
    return [r.dx_m for r in realize_details(candidates_specs, robot_paths, robot_models, model, direction_world,
                                            localization_m)]

"""Feasibility verdict of a solved joint path, with reasons a person can act on."""

from __future__ import annotations

import numpy as np

from agile_robosuite.ik import IKOptions


def beyond(value: float, limit: float, decimals: int = 2, style: str = "f", limit_format: str = "g") -> tuple[str, str]:
    """(value, limit) as text with enough decimals that a value past the limit never prints equal to it.

    0.3504 against 0.35 prints "0.3504" and "0.35", not "0.35 … (> 0.35)".
    """
    limit_text = format(limit, limit_format)
    for d in range(decimals, 12):
        text = format(value, f".{d}{style}")
        if float(text) != float(limit_text) or value == limit:
            return text, limit_text
    return repr(float(value)), limit_text


def _steps_text(steps: np.ndarray) -> str:
    return f" (and {len(steps) - 1} more steps)" if len(steps) > 1 else ""


def path_verdict(
    robot: str,
    joint_names: list[str],
    q_lower_rad: np.ndarray,  # (dof,)
    q_upper_rad: np.ndarray,  # (dof,)
    q: np.ndarray,  # (n, dof)
    pos_residual_m: np.ndarray,  # (n,)
    rot_residual_rad: np.ndarray,  # (n,)
    manipulability: np.ndarray,  # (n,)
    opts: IKOptions,
) -> tuple[bool, list[str]]:
    """(feasible, reasons). Every reason names the robot and the first offending step."""
    reasons: list[str] = []

    missed = np.flatnonzero((pos_residual_m > opts.pos_tol_m) | (rot_residual_rad > opts.rot_tol_rad))
    if len(missed):
        k = int(missed[0])
        worst = int(missed[np.argmax(pos_residual_m[missed])])
        reasons.append(
            f"{robot}: unreachable at step {k} by {pos_residual_m[k] * 1e3:.2f} mm, "
            f"{np.degrees(rot_residual_rad[k]):.2f} deg{_steps_text(missed)}; "
            f"worst {pos_residual_m[worst] * 1e3:.2f} mm at step {worst}"
        )

    # Only reached steps can be blamed on limits/singularities; a missed step already failed.
    ok = np.ones(len(q), dtype=bool)
    ok[missed] = False
    for j, name in enumerate(joint_names):
        low = ok & (q[:, j] - q_lower_rad[j] < opts.limit_margin_rad)
        high = ok & (q_upper_rad[j] - q[:, j] < opts.limit_margin_rad)
        for hits, side, lim in ((low, "lower", q_lower_rad[j]), (high, "upper", q_upper_rad[j])):
            steps = np.flatnonzero(hits)
            if len(steps):
                k = int(steps[0])
                reasons.append(
                    f"{robot}: joint {name} at its {side} limit ({q[k, j]:.3f} rad, limit {lim:.3f}) "
                    f"at step {k}{_steps_text(steps)}"
                )

    singular = np.flatnonzero(ok & (manipulability < opts.min_manipulability))
    if len(singular):
        k = int(singular[0])
        value, limit = beyond(manipulability[k], opts.min_manipulability, 2, "e", ".0e")
        reasons.append(f"{robot}: near a singularity at step {k}: manipulability {value} < {limit}{_steps_text(singular)}")

    if len(q) > 1:
        jump = np.abs(np.diff(q, axis=0)).max(axis=1)  # (n-1,)
        steps = np.flatnonzero(jump > opts.max_joint_step_rad)
        if len(steps):
            k = int(steps[0]) + 1
            value, limit = beyond(jump[k - 1], opts.max_joint_step_rad)
            reasons.append(
                f"{robot}: joint path jumps by {value} rad at step {k} "
                f"(> {limit} rad; IK switched branch){_steps_text(steps)}"
            )
    return not reasons, reasons

"""How far a compliant arm's tip slides off a ledge it lands on at speed (pure math, no I/O).

A tip arriving at speed ``v`` along the fit's axis onto a face across its motion (a latch lip's top, the part's
top face beyond the lead-in: :class:`agile_core.deviation.Ledges`) is stopped by an impulse along the axis. The
arm is not a point mass: its tip's mobility ``W = J M⁻¹ Jᵀ`` (3, 3), the tip velocity per unit impulse, couples
the axis with the directions across it, so the impulse that stops the tip also throws it sideways, unless the
contact's friction can hold it (the impulse that stops it without slip, ``W⁻¹ (v a)``, inside the friction
cone). Where it slides, Coulomb's impulse ``μ p`` opposes the slip and the tip leaves the impact with a lateral
velocity ``u`` (Routh's rigid impact, inelastic along the axis). It then slides on the face, held by the
controller's spring ``k`` and critical damping on the mass the tip shows along ``u`` with the axis blocked
(``1 / (û' W_red û)``, ``W_red = W_ll − W_la W_al / W_aa``): the excursion's peak ``|u| / (ω e)``, ``ω = √(k / m)``,
is the slide-off. An object that overlaps the ledge by less than that slides off it; the quasi-static probe
(first touch, :func:`agile_core.free_region.probe_ledges`) counts it as caught.

No constant is chosen: ``W`` from the robot model's Jacobian and joint inertia, ``v`` from the cell's timing of
the path (:mod:`agile_core.path_timing`), ``μ`` the contact's, ``k`` the robot's. Checked against the physics' own
catch threshold (docs/physics.md §3a): within 0.05 mm on 11 of 15 arms on the connector's lip, linear in the
speed (5 / 10 / 20 mm/s).
"""

from __future__ import annotations

import numpy as np


def _in_axis_frame(W: np.ndarray, axis: np.ndarray, lateral_axes: np.ndarray) -> np.ndarray:
    """(3, 3) the mobility ``W`` in the frame (l1, l2, a): the two lateral axes (2, 3), then the axis (3,)."""
    B = np.vstack([np.asarray(lateral_axes, dtype=float), np.asarray(axis, dtype=float)])
    return B @ np.asarray(W, dtype=float) @ B.T


def impact_velocity_m_per_s(W: np.ndarray, axis: np.ndarray, lateral_axes: np.ndarray, speed_m_per_s: float,
                            friction: float) -> np.ndarray:
    """(2,) the tip's velocity across the axis (in ``lateral_axes`` (2, 3)) just after a ledge stops it.

    ``W`` (3, 3) the tip's translational mobility (1/kg), ``axis`` (3,) the unit direction of motion into the part,
    ``speed_m_per_s`` the tip's speed along it, ``friction`` the contact's μ.
    """
    Wb = _in_axis_frame(W, axis, lateral_axes)
    W_ll, W_la, W_aa = Wb[:2, :2], Wb[:2, 2], float(Wb[2, 2])
    v = float(speed_m_per_s)
    if not (v > 0 and W_aa > 0):
        return np.zeros(2)
    stick = np.linalg.solve(Wb, np.array([0.0, 0.0, -v]))  # the impulse that stops the tip without slip
    if np.linalg.norm(stick[:2]) <= friction * abs(stick[2]):
        return np.zeros(2)
    # Slides the way the frictionless impulse throws it; friction's impulse μ p opposes that.
    throw = -W_la
    s = throw / np.linalg.norm(throw)
    p = v / (W_aa + friction * float(W_la @ s))  # the axial impulse that stops it (≥ 0 while it slides)
    if not p > 0:
        return np.zeros(2)
    return -p * (friction * (W_ll @ s) + W_la)


def excursion_m(velocity_m_per_s: np.ndarray, W: np.ndarray, axis: np.ndarray, lateral_axes: np.ndarray,
                k_n_per_m: float) -> np.ndarray:
    """(2,) how far the tip slides across the axis from ``velocity_m_per_s`` (2,) with the axis held by the ledge:
    the peak ``u t e^{−ωt}`` (at ``t = 1/ω``) of the critically damped spring ``k`` on the mass along ``u``."""
    u_vec = np.asarray(velocity_m_per_s, dtype=float)
    u = float(np.linalg.norm(u_vec))
    if not (u > 0 and k_n_per_m > 0):
        return np.zeros(2)
    Wb = _in_axis_frame(W, axis, lateral_axes)
    W_red = Wb[:2, :2] - np.outer(Wb[:2, 2], Wb[2, :2]) / Wb[2, 2]  # (2, 2) the mobility with the axis held
    d = u_vec / u
    mobility = float(d @ W_red @ d)  # 1/kg along u
    if not mobility > 0:
        return np.zeros(2)
    return u / (np.sqrt(k_n_per_m * mobility) * np.e) * d  # ω = √(k / m), m = 1 / mobility


def slide_off_m(W: np.ndarray, axis: np.ndarray, lateral_axes: np.ndarray, speed_m_per_s: float,
                friction: float, k_n_per_m: float) -> np.ndarray:
    """(2,) where the tip slides to across the axis (in ``lateral_axes``) after landing on a ledge (module doc)."""
    u = impact_velocity_m_per_s(W, axis, lateral_axes, speed_m_per_s, friction)
    return excursion_m(u, W, axis, lateral_axes, k_n_per_m)

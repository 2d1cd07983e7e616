"""Physics check: real robosuite robot models in real MuJoCo scenes under impedance control."""

from __future__ import annotations

import numpy as np
import pytest

from agile_core.geometry import invert
from agile_core.path_timing import path_times_s
from agile_core.robots import load_robots
from agile_physics.controller import ImpedanceGains, critical_damping, rotation_error_world, stiffness_matrix
from agile_physics.joint_targets import solve_site_ik
from agile_physics.noise import RP_PER_SIGMA, run_seeds, sample_run_errors
from agile_physics.reference import peg_hole_geoms, straight_insertion
from agile_physics.run import execute
from agile_physics.scene import build_scene, robosuite_robot
from agile_physics.stiffness import measure_stiffness_n_per_m

ROBOTS = ["panda", "ur5e", "iiwa"]
PEG_LEN_M = 0.04


def _spec(name):
    return load_robots()[name].spec


def _grasp():
    G = np.eye(4)
    G[:3, :3] = np.diag([1.0, -1.0, -1.0])  # grasp z toward the tip
    G[2, 3] = PEG_LEN_M
    return G


def _T_part(dx_m=0.0):
    T = np.eye(4)
    T[:3, 3] = [dx_m, 0.0, 0.1]
    return T


def _reference_scene(spec, T_world_part, clearance_m=0.0002):
    T_flange_object = spec.tool.matrix() @ invert(_grasp())
    scene = build_scene(spec.model_name, spec.base.matrix(), peg_hole_geoms(clearance_m=clearance_m), T_world_part,
                        T_flange_object)
    return scene


# -- pure math -----------------------------------------------------------------
def test_critical_damping_is_2_sqrt_km_per_axis():
    Lam = np.diag([2.0, 3.0, 4.0, 0.1, 0.2, 0.3])
    K = stiffness_matrix(1500.0, lever_m=0.1)
    np.testing.assert_allclose(np.diag(critical_damping(Lam, K)), 2 * np.sqrt(np.diag(K) * np.diag(Lam)), rtol=1e-12)


def test_rotation_error_is_the_rotation_vector():
    from scipy.spatial.transform import Rotation

    rv = np.array([0.1, -0.2, 0.05])
    R = Rotation.from_euler("xyz", [0.3, 0.1, -0.4]).as_matrix()
    R_des = Rotation.from_rotvec(rv).as_matrix() @ R
    np.testing.assert_allclose(rotation_error_world(R_des, R), rv, atol=1e-12)


def test_repeatability_maps_to_iso9283_rp():
    r_m = 0.1e-3
    offsets = np.array([sample_run_errors(s, r_m).robot_offset_world_m for s in run_seeds(1, 4000)])
    l = np.linalg.norm(offsets - offsets.mean(0), axis=1)
    np.testing.assert_allclose(l.mean() + 3 * l.std(), r_m, rtol=0.03)
    assert RP_PER_SIGMA == pytest.approx(3.616, abs=1e-3)


def test_localization_error_is_shared_across_robots():
    a = sample_run_errors(123, 0.1e-3, 0.3e-3)
    b = sample_run_errors(123, 0.15e-3, 0.3e-3)
    np.testing.assert_allclose(a.T_measured_true, b.T_measured_true)
    assert not np.allclose(a.robot_offset_world_m, b.robot_offset_world_m)


# -- the controller in the real scene ------------------------------------------
@pytest.mark.parametrize("name", ROBOTS)
def test_measured_stiffness_matches_yaml(name):
    """Push the tip with 20 N, read the displacement: k within 10 % (joint friction loss included)."""
    spec = _spec(name)
    scene = _reference_scene(spec, _T_part())
    q, res = solve_site_ik(scene, _T_part() @ straight_insertion()[0], robosuite_robot(spec.model_name).init_qpos)
    assert res < 1e-5
    gains = ImpedanceGains(stiffness_matrix(spec.stiffness_n_per_m))
    for axis in range(3):
        k = measure_stiffness_n_per_m(scene, gains, q, 20.0 * np.eye(3)[axis])
        np.testing.assert_allclose(k, spec.stiffness_n_per_m, rtol=0.10, err_msg=f"{name} axis {axis}")
    # Without robosuite's joint friction loss the controller is exactly the YAML stiffness.
    scene.model.dof_frictionloss[:] = 0.0
    k = measure_stiffness_n_per_m(scene, gains, q, np.array([0.0, 20.0, 0.0]), settle_s=3.0)
    np.testing.assert_allclose(k, spec.stiffness_n_per_m, rtol=0.02)


def _insert(spec, T_true, clearance_m=0.0002, unlimited_torque=False, **kw):
    scene = _reference_scene(spec, T_true, clearance_m)
    if unlimited_torque:
        scene.model.actuator_ctrlrange[:] = [-1e12, 1e12]
    path = _T_part() @ straight_insertion(approach_m=0.01, n=12)
    q, _ = solve_site_ik(scene, path[0], robosuite_robot(spec.model_name).init_qpos)
    gains = ImpedanceGains(stiffness_matrix(spec.stiffness_n_per_m))
    times = path_times_s(path, None, 0.01)
    return execute(scene, gains, path, times, q, None, path, T_true @ straight_insertion()[-1], 0.002, **kw)


def test_misaligned_part_gives_larger_contact_forces():
    spec = _spec("panda")
    aligned = _insert(spec, _T_part(0.0))
    runs = [_insert(spec, _T_part(e)) for e in (0.0004, 0.0008)]  # inside the 1 mm lead-in, beyond the 0.1 mm gap
    assert all(r.status == "ok" and r.success for r in [aligned, *runs])
    assert all(r.touched for r in runs)
    assert runs[0].hold_contact_force_n > aligned.hold_contact_force_n + 0.2
    assert runs[1].hold_contact_force_n > runs[0].hold_contact_force_n
    assert runs[1].mean_contact_force_n > runs[0].mean_contact_force_n > aligned.mean_contact_force_n
    # Held in the hole against the wall, the force grows with the misalignment at the YAML stiffness (Hooke).
    slope_n_per_m = (runs[1].hold_contact_force_n - runs[0].hold_contact_force_n) / 0.0004
    np.testing.assert_allclose(slope_n_per_m, spec.stiffness_n_per_m, rtol=0.2)


def test_unstable_run_is_detected_and_stopped():
    spec = _spec("ur5e")
    # 1e8 N/m with unsaturated motors: omega*dt >> 2, the 500 Hz loop diverges.
    r = _insert(spec.model_copy(update={"stiffness_n_per_m": 1e8}), _T_part(0.0), unlimited_torque=True)
    assert r.status == "unstable"
    assert "t = " in r.reason
    assert np.isnan(r.peak_contact_force_n)
    # An exploding contact force stops the run too (threshold lowered so a normal contact trips it).
    r = _insert(spec, _T_part(0.0008), max_force_n=0.5)
    assert r.status == "unstable" and "exceeded" in r.reason

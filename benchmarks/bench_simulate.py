"""One physics run per robot: our impedance loop vs robosuite's own OSC controller, same scene, same path.

For each shipped robot (robots/*.yaml) one insertion of the task's object is
simulated in the *same* compiled MuJoCo scene (robosuite robot model + part +
held object, built by agile_physics.scene) along the *same* robot-context path
(the robot plugin's IK of the task's shipped trained nominal path,
``tasks/<task>/nominal.npz``; the benchmark stops with the task's error if it
does not load):

* ours: agile_physics.run.execute — τ = Jᵀ(KΔx + D(ẋ_d − ẋ) + Λẍ_d) + bias with
  K the YAML stiffness in N/m, critically damped in Λ, null-space posture,
  contact forces read every step;
* peer: robosuite 1.5.1's OperationalSpaceController (OSC_POSE, absolute
  world-frame goals, kp = the YAML stiffness, damping_ratio 1), stepping the
  same model through robosuite's MjSim, reading contact forces the same way.
  Its kp is an acceleration gain (wrench = Λ·kp·e), so its stiffness in N/m
  is Λ·kp and depends on the posture: it is a speed peer, not a stiffness peer.

Metric: wall time of one run (sum over the three robots), median of repeats
after a warm-up; the notes give both controllers' RMS deviation.
Run: .venv/bin/python benchmarks/bench_simulate.py [--repeats 3] [--task peg_in_hole]
The last line is the JSON summary (ratio > 1: ours is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "plugins"))

from agile_core.geometry import invert  # noqa: E402
from agile_core.interfaces import NominalPath  # noqa: E402
from agile_core.registry import default_registry  # noqa: E402
from agile_core.robots import load_robots  # noqa: E402
from agile_physics.controller import ImpedanceGains, stiffness_matrix  # noqa: E402
from agile_physics.quiet import import_robosuite  # noqa: E402
from agile_physics.run import DEFAULT_SETTLE_S, DEFAULT_HOLD_S, contact_force_on_object_world, execute  # noqa: E402
from agile_physics.scene import PREFIX, build_scene  # noqa: E402
from agile_core.path_timing import DEFAULT_SPEED_LIMIT_M_PER_S, path_times_s  # noqa: E402
from agile_physics.trajectory import sample_path  # noqa: E402


def nominal_for(task) -> tuple[NominalPath, str]:
    """The task's shipped trained path (raises with the task's reason if it is missing or stale)."""
    nominal = task.nominal_path()
    return nominal, f"trained nominal path, policy {nominal.policy_sha256[:12]}"


def run_osc(scene, spec, T_cmd, times, q0, T_nom):
    """The same run under robosuite's OSC; returns (wall s, rms deviation mm, peak force N)."""
    import_robosuite()
    from robosuite.controllers.parts.arm.osc import OperationalSpaceController
    from robosuite.utils.binding_utils import MjSim

    m = scene.model
    sim = MjSim(m)
    d = sim.data._data
    t0 = time.perf_counter()
    d.qpos[scene.qpos_adr] = q0
    d.qvel[:] = 0.0
    sim.forward()
    jids = [int(m.dof_jntid[a]) for a in scene.dof_adr]
    act = scene.actuator_ids
    k = spec.stiffness_n_per_m
    osc = OperationalSpaceController(
        sim, ref_name="object_frame",
        joint_indexes={"joints": jids, "qpos": list(scene.qpos_adr), "qvel": list(scene.dof_adr)},
        actuator_range=(m.actuator_ctrlrange[act, 0], m.actuator_ctrlrange[act, 1]),
        kp=[k, k, k, k * 0.15**2, k * 0.15**2, k * 0.15**2], damping_ratio=1, input_type="absolute",
        input_ref_frame="world", control_ori=True, uncouple_pos_ori=True, lite_physics=True,
        part_name="right", naming_prefix=PREFIX,
    )
    base = m.body(PREFIX + "base").id
    osc.update_origin(np.array(d.xpos[base]), np.array(d.xmat[base]).reshape(3, 3))
    from scipy.spatial.transform import Rotation

    dt = m.opt.timestep
    n_steps = int(np.ceil((DEFAULT_SETTLE_S + times[-1] + DEFAULT_HOLD_S) / dt))
    t_path = np.arange(n_steps) * dt - DEFAULT_SETTLE_S
    T_end = times[-1]
    u = np.clip(t_path / T_end, 0.0, 1.0)
    T_des, _ = sample_path(T_cmd, times, T_end * u * u * (3 - 2 * u), clock_s=t_path)
    T_n, _ = sample_path(T_nom, times, T_end * u * u * (3 - 2 * u), clock_s=t_path)
    rotvec = Rotation.from_matrix(T_des[:, :3, :3]).as_rotvec()
    f6 = np.zeros(6)
    dev = np.zeros(n_steps)
    peak = 0.0
    # contact_force_on_object_world reads scene.data: point it at the OSC's data for this run.
    saved = scene.data
    scene.data = d
    try:
        for i in range(n_steps):
            osc.set_goal(np.concatenate([T_des[i, :3, 3], rotvec[i]]))
            tau = osc.run_controller()
            d.ctrl[act] = np.clip(tau, m.actuator_ctrlrange[act, 0], m.actuator_ctrlrange[act, 1])
            dev[i] = np.linalg.norm(d.site_xpos[scene.site_id] - T_n[i, :3, 3])
            mujoco.mj_step(m, d)
            osc.new_update = True
            f, _ = contact_force_on_object_world(scene, f6)
            peak = max(peak, float(np.linalg.norm(f)))
    finally:
        scene.data = saved
    wall = time.perf_counter() - t0
    moving = t_path >= 0
    return wall, float(np.sqrt(np.mean(dev[moving] ** 2)) * 1e3), peak


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--task", default="peg_in_hole")
    args = ap.parse_args()
    reg = default_registry()
    task = reg.task(args.task)
    nominal, source = nominal_for(task)
    T_world_part = np.eye(4)
    T_world_part[2, 3] = 0.1
    nominal_world = nominal.transformed(T_world_part)
    robots = load_robots([], reg.model_names())
    setups = []
    for name, loaded in robots.items():
        spec = loaded.spec
        model = reg.robot_model(spec)
        T_fo = spec.tool.matrix() @ invert(task.T_object_grasp)
        path = model.solve_path(nominal_world.poses(), T_fo)
        if not path.feasible:
            print(f"{name}: infeasible ({'; '.join(path.reasons)}), skipped")
            continue
        t0 = time.perf_counter()
        scene = build_scene(spec.model_name, spec.base.matrix(), task.geoms(), T_world_part, T_fo)
        build_s = time.perf_counter() - t0
        times = path_times_s(nominal_world.poses(), nominal.t_s, DEFAULT_SPEED_LIMIT_M_PER_S)
        setups.append((name, spec, scene, path, times, build_s))
    goal = T_world_part @ nominal.poses()[-1]

    def ours_once():
        out = {}
        for name, spec, scene, path, times, _ in setups:
            gains = ImpedanceGains(stiffness_matrix(spec.stiffness_n_per_m))
            t0 = time.perf_counter()
            r = execute(scene, gains, path.T_world_object, times, path.q[0], path.q, nominal_world.poses(), goal, 2e-3)
            out[name] = (time.perf_counter() - t0, r.rms_deviation_mm, r.peak_contact_force_n, r.status)
        return out

    def peer_once():
        return {name: run_osc(scene, spec, path.T_world_object, times, path.q[0], nominal_world.poses())
                for name, spec, scene, path, times, _ in setups}

    ours_once(), peer_once()  # warm-up
    ours_t, peer_t, ours_last, peer_last = [], [], None, None
    for _ in range(args.repeats):
        ours_last = ours_once()
        ours_t.append(sum(v[0] for v in ours_last.values()))
        peer_last = peer_once()
        peer_t.append(sum(v[0] for v in peer_last.values()))
    sim_s = {name: float(times[-1] + DEFAULT_SETTLE_S + DEFAULT_HOLD_S) for name, _, _, _, times, _ in setups}
    print(f"task {args.task} ({source}); simulated seconds per run: {sim_s}")
    print(f"{'robot':8s} {'build s':>8s} {'ours s':>8s} {'osc s':>8s} {'ours rms mm':>12s} {'osc rms mm':>11s} "
          f"{'ours peak N':>12s} {'osc peak N':>11s}")
    for name, _, _, _, _, build_s in setups:
        o, p = ours_last[name], peer_last[name]
        print(f"{name:8s} {build_s:8.2f} {o[0]:8.3f} {p[0]:8.3f} {o[1]:12.3f} {p[1]:11.3f} {o[2]:12.2f} {p[2]:11.2f}")
    ours, peer = float(np.median(ours_t)), float(np.median(peer_t))
    worst_run = max(max(v[0] for v in ours_last.values()) + max(s[5] for s in setups), 0.0)
    print(json.dumps({
        "bench": "simulate",
        "ours": round(ours, 4),
        "peer": round(peer, 4),
        "unit": "s per run (sum over robots)",
        "ratio": round(peer / ours, 3),
        "better": "lower",
        "notes": (f"{len(setups)} robots, {args.task} ({source}); same scene and path; peer = robosuite "
                  f"OperationalSpaceController (kp = YAML stiffness as accel. gain, damping 1); slowest single "
                  f"run incl. scene build {worst_run:.2f} s (target <= 10 s); rms deviation mm ours "
                  + ", ".join(f"{n}={ours_last[n][1]:.3f}" for n in ours_last) + "; osc "
                  + ", ".join(f"{n}={peer_last[n][1]:.3f}" for n in peer_last)),
    }))


if __name__ == "__main__":
    main()

"""IK along a path: ours (pinocchio DLS, agile_robosuite) vs mink (MuJoCo + QP) on the same 200 points.

For each shipped robot (robots/*.yaml) the same 200-point object path (a 100 mm
descent onto the default part pose with a 10 mm helix and a 30 degree turn) is
solved warm-started point after point. Both solvers stop a point at the same
tolerance (1e-7 m, 1e-6 rad) or after 50 iterations and respect joint limits.
Throughput = path points per second on one core (median of repeats after a
warm-up); residuals are the worst object position error over the path.

Run: .venv/bin/python benchmarks/bench_ik.py [--repeats 5]
The last line is the JSON summary (ratio > 1: ours is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the target is stated

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agile_core.cell import default_T_world_part  # noqa: E402
from agile_core.geometry import invert, pose_to_matrix  # noqa: E402
from agile_core.robots import load_robots  # noqa: E402
from agile_robosuite.ik import IKOptions  # noqa: E402
from agile_robosuite.model import RobosuiteRobot  # noqa: E402
from timing import timed  # noqa: E402

N_POINTS = 200
POS_TOL_M, ROT_TOL_RAD, MAX_ITER = 1e-7, 1e-6, 50
T_OBJECT_GRASP = pose_to_matrix([0.0, 0.0, 0.05], [180, 0, 0])


def object_path(n=N_POINTS) -> np.ndarray:
    """(n, 4, 4) T_part_object."""
    s = np.linspace(0.0, 1.0, n)
    T = np.stack([pose_to_matrix([0.01 * np.cos(4 * np.pi * si), 0.01 * np.sin(4 * np.pi * si), 0.1 * (1 - si)],
                                 [0, 0, 30 * si]) for si in s])
    return T


def run_ours(robot: RobosuiteRobot, T_world_object, T_flange_object, repeats):
    robot.ik_options = IKOptions(fine_pos_m=POS_TOL_M, fine_rot_rad=ROT_TOL_RAD, max_iter_track=MAX_ITER)
    first = robot.solve_path(T_world_object, T_flange_object)  # warm-up; also the common start posture
    q0 = first.q[0]
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        path = robot.solve_path(T_world_object, T_flange_object, q_start=q0)
        times.append(time.perf_counter() - t)
    return float(np.median(times)), path, q0


def _mujoco_model(xml: Path) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(xml))
    for mesh in spec.meshes:
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL  # Sawyer-style thin meshes; no effect on kinematics
    return spec.compile()


def run_mink(robot: RobosuiteRobot, T_world_object, T_flange_object, q0, repeats):
    import mink

    model = _mujoco_model(robot.mjcf_path)
    T_base_flange = robot._T_base_world @ T_world_object @ invert(T_flange_object)  # (n, 4, 4), mink's world = base
    targets = [mink.SE3.from_matrix(T) for T in T_base_flange]
    limits = [mink.ConfigurationLimit(model)]
    fid = robot.arm.flange

    def solve():
        cfg = mink.Configuration(model, q0.copy())
        task = mink.FrameTask(fid, "body", position_cost=1.0, orientation_cost=1.0)
        q = np.zeros((len(targets), model.nq))
        for k, target in enumerate(targets):
            task.set_target(target)
            for _ in range(MAX_ITER):
                err = task.compute_error(cfg)
                if np.linalg.norm(err[:3]) <= POS_TOL_M and np.linalg.norm(err[3:]) <= ROT_TOL_RAD:
                    break
                vel = mink.solve_ik(cfg, [task], 1.0, "daqp", damping=1e-12, limits=limits)
                cfg.integrate_inplace(vel, 1.0)
            q[k] = cfg.q
        return q

    t_median_s, q = timed(solve, repeats)
    T_achieved = np.stack([robot.fk(qk) for qk in q]) @ T_flange_object
    residual = np.linalg.norm(T_achieved[:, :3, 3] - T_world_object[:, :3, 3], axis=1)
    return t_median_s, residual


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    T_world_object = default_T_world_part() @ object_path()
    rows = []
    for loaded in load_robots().values():
        robot = RobosuiteRobot(loaded.spec)
        T_flange_object = loaded.spec.tool.matrix() @ invert(T_OBJECT_GRASP)
        t_ours, path, q0 = run_ours(robot, T_world_object, T_flange_object, args.repeats)
        t_mink, res_mink = run_mink(robot, T_world_object, T_flange_object, q0, args.repeats)
        rows.append({
            "robot": loaded.spec.name, "dof": robot.dof, "feasible": path.feasible,
            "ours_points_per_s": N_POINTS / t_ours, "mink_points_per_s": N_POINTS / t_mink,
            "ours_max_residual_mm": float(path.pos_residual_m.max() * 1e3),
            "mink_max_residual_mm": float(res_mink.max() * 1e3),
        })
        r = rows[-1]
        print(f"{r['robot']:6s} dof {r['dof']}  ours {r['ours_points_per_s']:8.0f} pts/s  max res {r['ours_max_residual_mm']:.2e} mm"
              f"   mink {r['mink_points_per_s']:8.0f} pts/s  max res {r['mink_max_residual_mm']:.2e} mm"
              f"   feasible {r['feasible']}")
    # Headline: the 7-DoF arms (the issue's target is stated for a 7-DoF arm), geometric mean over them.
    seven = [r for r in rows if r["dof"] == 7] or rows
    ours = float(np.exp(np.mean([np.log(r["ours_points_per_s"]) for r in seven])))
    peer = float(np.exp(np.mean([np.log(r["mink_points_per_s"]) for r in seven])))
    notes = "; ".join(
        f"{r['robot']}: ours {r['ours_points_per_s']:.0f} pts/s res {r['ours_max_residual_mm']:.1e} mm, "
        f"mink {r['mink_points_per_s']:.0f} pts/s res {r['mink_max_residual_mm']:.1e} mm"
        for r in rows
    )
    print(json.dumps({
        "bench": "ik", "ours": round(ours, 1), "peer": round(peer, 1), "unit": "path points/s (7-DoF, 1 core)",
        "ratio": round(ours / peer, 3), "better": "higher",
        "notes": f"200-point warm-started path, tol 1e-7 m/1e-6 rad, peer mink 1.2 + daqp; {notes}",
    }))


if __name__ == "__main__":
    main()

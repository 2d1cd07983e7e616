"""Kinematic env semantics: blocked moves, rewards, termination, goal sampling, thread, TorchRL specs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from agile_learning.env import AssemblyEnv
from agile_learning.kinematic import R_COLLISION, R_GOAL, KinematicBatch, goal_cloud_box_m
from agile_tasks.task import AssemblyTask

PROJECT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def peg():
    return AssemblyTask(PROJECT / "tasks" / "peg_in_hole")


@pytest.fixture(scope="module")
def screw():
    return AssemblyTask(PROJECT / "tasks" / "screwing")


def full(u: float, b: float) -> float:
    """Policy output that commands the fraction ``u`` of the step bound past a dead band ``b``."""
    return np.sign(u) * (b + abs(u) * (1 - b))


def test_reset_starts_assembled_and_goals_fill_the_cloud(peg):
    w = KinematicBatch(peg, 2000, seed=1)
    np.testing.assert_allclose(w.pos_m, np.tile(peg.assembled_pos_m, (2000, 1)))
    lo, hi = goal_cloud_box_m(peg)
    assert np.all(w.goal_m >= lo) and np.all(w.goal_m <= hi)
    # Uniform: every octant of the cloud gets goals.
    mid = (lo + hi) / 2
    octant = ((w.goal_m > mid) * [1, 2, 4]).sum(1)
    assert np.bincount(octant, minlength=8).min() > 150


def test_blocked_move_stays_and_costs_collision_reward(peg):
    w = KinematicBatch(peg, 3, seed=0)
    b = w.deadband
    a = peg.assembled_pos_m
    act = np.array([[0.0, 0.0, full(1.0, b)], [full(0.2, b), 0.0, 0.0], [0.0, 0.0, 0.0]])  # up 3 mm; 0.6 mm sideways; still
    out = w.step(act)
    np.testing.assert_array_equal(out["blocked"], [False, True, False])
    np.testing.assert_allclose(w.pos_m[0], a + [0, 0, 3e-3])
    np.testing.assert_allclose(w.pos_m[1], a)  # the wall blocked it: no motion
    d = np.linalg.norm(w.goal_m - w.pos_m, axis=1)
    np.testing.assert_allclose(out["reward"], -d / 0.01 + np.array([0.0, R_COLLISION, 0.0]))
    assert not out["terminated"].any() and not out["truncated"].any()


def test_goal_reward_terminates_and_truncation_at_max_steps(peg):
    w = KinematicBatch(peg, 2, seed=0)
    w.pos_m[:] = w.goal_m + [[0.0, 0.0, 1.5e-3], [0.0, 0.0, 10e-3]]  # free space above the part
    w.steps[1] = w.max_steps - 1
    out = w.step(np.zeros((2, 3)))
    np.testing.assert_array_equal(out["terminated"], [True, False])
    np.testing.assert_array_equal(out["truncated"], [False, True])
    np.testing.assert_allclose(out["reward"][0], -1.5e-3 / 0.01 + R_GOAL)


def test_screw_thread_couples_rotation_and_forbids_pulling_out(screw):
    w = KinematicBatch(screw, 3, seed=0)
    b = w.deadband
    a = screw.assembled_pos_m
    # A full turn unscrews one pitch; a pure pull in the thread strips it (blocked);
    # pulling while turning is just as bad.
    act = np.array([[0, 0, 0, 1.0], [0, 0, full(0.5, b), 0], [0, 0, full(0.5, b), 1.0]])
    out = w.step(act)
    np.testing.assert_array_equal(out["blocked"], [False, True, True])
    np.testing.assert_allclose(w.pos_m[0], a + [0, 0, 1.25e-3])
    np.testing.assert_allclose(w.psi_rad[0], 2 * np.pi)
    np.testing.assert_allclose(w.quats_wxyz()[0], [-1, 0, 0, 0], atol=1e-12)
    # Screwing in further drives the head into the part: MuJoCo blocks it.
    w2 = KinematicBatch(screw, 1, seed=0)
    assert w2.step(np.array([[0, 0, 0, -1.0]]))["blocked"][0]
    # 6.4 turns (8 mm / 1.25 mm) free the screw; then it may move straight up.
    n_turn_steps = int(np.ceil(8.0 / 1.25))
    for _ in range(n_turn_steps):
        assert not w2.step(np.array([[0, 0, 0, 1.0]]))["blocked"][0]
    assert w2.pos_m[0, 2] >= 0.0
    assert not w2.step(np.array([[0, 0, full(1.0, b), 0]]))["blocked"][0]


def test_torchrl_env_specs_and_partial_reset(peg):
    env = AssemblyEnv(peg, n_envs=8, seed=0)
    check_env_specs(env)
    td = env.reset()
    up = torch.zeros(8, 3)
    up[:, 2] = 1.0
    td.set("action", up)
    td = env.step(td)
    assert td["next", "observation"].shape == (8, 6)
    z_cm = td["next", "observation"][:, 2]
    np.testing.assert_allclose(z_cm.numpy(), np.full(8, -2.0 + 0.3), atol=1e-6)  # observation in cm, part frame
    mask = torch.zeros(8, 1, dtype=torch.bool)
    mask[3] = True
    env.reset(TensorDict({"_reset": mask}, batch_size=[8]))
    np.testing.assert_allclose(env.core.pos_m[3], peg.assembled_pos_m)
    np.testing.assert_allclose(env.core.pos_m[2], peg.assembled_pos_m + [0, 0, 3e-3])


def test_screw_observation_carries_thread_engagement(screw):
    w = KinematicBatch(screw, 2, seed=0)
    w.pos_m[1] = [0.0, 0.0, 1e-3]
    obs = w.observation()
    assert obs.shape == (2, 7)
    np.testing.assert_array_equal(obs[:, 6], [1.0, 0.0])
    np.testing.assert_allclose(obs[:, :3], w.pos_m / 0.01, rtol=1e-6)


@pytest.mark.parametrize("name", ["peg_in_hole", "screwing"])
def test_reused_distances_give_the_same_episodes_bit_for_bit(name):
    # KinematicBatch asks MuJoCo only for poses an episode has not just checked (standing still in
    # the dead band, repeating a blocked move); the episodes must be those of checking every pose.
    t = AssemblyTask(PROJECT / "tasks" / name)
    a, b = KinematicBatch(t, 32, seed=3, stagger=True), KinematicBatch(t, 32, seed=3, stagger=True)
    b.distance_m = lambda pos, psi: b.collider.min_distance_m(pos, b.quats_wxyz(psi))  # no reuse
    rng = np.random.default_rng(0)
    checked = []
    check = a.collider.min_distance_m
    a.collider.min_distance_m = lambda pos, quat, active: checked.append(int(active.sum())) or check(pos, quat, active)
    for i in range(120):
        act = rng.normal(0.0, 0.2, (32, a.action_dim))  # most translations inside the dead band
        act[rng.random(32) < 0.3] *= 5.0
        act[rng.random(32) < 0.5, 3:] = 0.0  # screwing: not turning either
        if i % 7 == 0:
            act[:] = act[0]  # the same blocked push again, too
        oa, ob = a.step(act), b.step(act)
        for k in ob:
            assert np.array_equal(oa[k], ob[k]), k
        assert np.array_equal(a.pos_m, b.pos_m) and np.array_equal(a.psi_rad, b.psi_rad)
        done = ob["terminated"] | ob["truncated"]
        if done.any():
            a.reset(done)
            b.reset(done)
    assert sum(checked) < 0.8 * 120 * 32  # poses were reused
    a.collider.min_distance_m = check
    # The masked collider call: unchecked copies park, checked ones give the unmasked distance.
    pos, quat = a.pos_m + [0.0, 0.0, -2e-4], a.quats_wxyz()
    mask = rng.random(32) < 0.5
    full_d = a.collider.min_distance_m(pos, quat)
    part = a.collider.min_distance_m(pos, quat, active=mask)
    assert np.array_equal(part[mask], full_d[mask]) and not part[~mask].any()


def test_scene_copies_are_the_single_scene_geom_for_geom(peg):
    # The copies' geoms are unnamed (the name check made compiling 256 copies twice as slow);
    # every copy still has the single scene's geoms, in the same order, with the same numbers.
    import mujoco

    from agile_core.task_scene import scene_xml

    one = mujoco.MjModel.from_xml_string(scene_xml(peg.name, peg.geoms()))
    many = mujoco.MjModel.from_xml_string(scene_xml(peg.name, peg.geoms(), n_copies=4))
    assert many.ngeom == 4 * one.ngeom and many.nbody == 4 * (one.nbody - 1) + 1
    for field in ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_contype", "geom_conaffinity",
                  "geom_margin", "geom_gap", "geom_condim", "geom_rbound", "geom_aabb"):
        np.testing.assert_array_equal(getattr(many, field), np.tile(getattr(one, field), (4,) + (1,) * (getattr(one, field).ndim - 1)), err_msg=field)
    assert many.body("object_3").id == 8  # found by name: the bodies keep theirs

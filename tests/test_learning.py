"""PPO, checkpoints, policy files, nominal paths and the shipped policies."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import torch

from agile_core.errors import ConfigError
from agile_core.geometry import pose_to_matrix
from agile_core.collision import BatchCollider
from agile_learning.kinematic import goal_cloud_box_m
from agile_learning.policy import load_policy
from agile_learning.ppo import train
from agile_learning.rollout import nominal_from_rollout, run_episodes
from agile_tasks.task import AssemblyTask, file_sha256

PROJECT = Path(__file__).resolve().parents[1]
TASKS = ["peg_in_hole", "screwing", "connector_insertion"]


def task(name: str) -> AssemblyTask:
    return AssemblyTask(PROJECT / "tasks" / name)


def small(t: AssemblyTask, **kw):
    base = dict(n_envs=64, frames_per_batch=2048, minibatch_size=512, epochs=4)
    return t.spec.ppo.model_copy(update={**base, **kw})


def test_short_ppo_run_improves_return(tmp_path):
    t = task("peg_in_hole")
    res = train(t, small(t, frames=16 * 2048), tmp_path, seed=0, eval_every=0, write_nominal=False)
    rewards = [r["reward"] for r in res.history]
    blocked = [r["blocked_rate"] for r in res.history]
    # The policy learns to leave the 0.1 mm fit without hitting the wall: fewer blocked
    # moves (-10 each) and a higher mean reward per step.
    assert np.mean(rewards[-3:]) > np.mean(rewards[:3]) + 1.0, rewards
    assert np.mean(blocked[-3:]) < 0.6 * np.mean(blocked[:3]), blocked


def _csv_steps(path: Path) -> list[int]:
    with open(path) as f:
        return [int(float(row[0])) for row in csv.reader(f)]


def test_checkpoint_resume_continues_frame_count(tmp_path):
    t = task("connector_insertion")
    first = train(t, small(t, frames=2 * 2048), tmp_path, seed=1, eval_every=0, write_nominal=False)
    assert first.frames == 4096
    ck = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert ck["frames"] == 4096 and ck["task"] == t.name
    again = train(t, small(t, frames=4 * 2048), tmp_path, seed=1, resume=True, eval_every=0, write_nominal=False)
    assert again.frames == 8192
    assert [r["frames"] for r in again.history] == [6144, 8192]
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=True)["frames"] == 8192
    assert _csv_steps(tmp_path / "logs" / "scalars" / "reward.csv") == [2048, 4096, 6144, 8192]
    assert load_policy(tmp_path / "policy.pt", t.name).act_dim == 3


def test_corrupt_checkpoint_and_foreign_policy_are_one_line_errors(tmp_path, cli):
    t = task("peg_in_hole")
    ck = tmp_path / "checkpoint.pt"
    ck.write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError) as e:
        train(t, small(t, frames=2048), tmp_path, resume=True, eval_every=0)
    assert str(ck) in str(e.value) and "corrupt" in str(e.value) and "\n" not in str(e.value)
    r = cli("learn", "peg_in_hole", "--out", str(tmp_path), "--resume", "--frames", "2048")
    assert r.exit_code == 1 and r.output.count("\n") == 1 and str(ck) in r.output
    assert ck.read_bytes() == b"not a checkpoint"  # nothing overwritten
    assert not (tmp_path / "policy.pt").exists()

    foreign = task("peg_in_hole").policy_path
    before = file_sha256(foreign)
    r = cli("check-policy", "screwing", "--policy", str(foreign))
    assert r.exit_code == 1 and "trained for task 'peg_in_hole', not 'screwing'" in r.output
    assert r.output.count("\n") == 1 and file_sha256(foreign) == before
    r = cli("check-policy", "screwing", "--policy", str(ck))
    assert r.exit_code == 1 and "corrupt" in r.output and r.output.count("\n") == 1


@pytest.mark.parametrize("name", TASKS)
def test_shipped_policy_reaches_goals_without_collision(name):
    t = task(name)
    net = load_policy(t.policy_path, name)  # weights_only=True inside
    r = run_episodes(t, net, 32, seed=123)
    assert r["success"].all() and not r["collided"].any()


@pytest.mark.parametrize("name", TASKS)
def test_shipped_nominal_path_is_reversed_rollout_and_collision_free(name):
    t = task(name)
    path = t.nominal_path()
    assert path.frame == "part" and path.task == name and path.policy_sha256 == file_sha256(t.policy_path)
    np.testing.assert_allclose(path.positions_m[-1], t.assembled_pos_m, atol=1e-12)  # ends assembled
    lo, hi = goal_cloud_box_m(t)
    center = (lo + hi) / 2
    assert np.linalg.norm(path.positions_m[0] - center) < t.spec.env.goal_tolerance_mm * 1e-3
    assert np.all(np.diff(path.t_s) > 0) and np.diff(path.t_s).max() <= t.spec.env.step_time_s + 1e-12
    # Quaternions are unambiguous: no point turns more than 30 deg from the previous one.
    dots = np.abs(np.sum(path.quats_wxyz[1:] * path.quats_wxyz[:-1], axis=1))
    assert np.all(2 * np.arccos(np.clip(dots, -1, 1)) <= np.deg2rad(30) + 1e-9)
    # Regenerating from the shipped policy gives the same path (deterministic rollout).
    again = nominal_from_rollout(t, load_policy(t.policy_path, name), path.policy_sha256)
    # Same to well under a micrometre: float32 torch kernels differ between CPUs (AVX2 / AVX-512) in the last
    # bits (seen: 2.4e-10 m on an AMD Zen machine against the Intel-made shipped path), never in a decision.
    np.testing.assert_allclose(again.positions_m, path.positions_m, rtol=0, atol=1e-7)
    # Collision-free along the whole path, also between the points (50 samples per segment).
    s = np.linspace(0.0, 1.0, 50)[None, :, None]
    pos = (path.positions_m[:-1, None] + s * np.diff(path.positions_m, axis=0)[:, None]).reshape(-1, 3)
    quat = np.repeat(path.quats_wxyz[:-1], 50, axis=0)  # the bodies are round where they turn
    d = BatchCollider(t.geoms(), len(pos)).min_distance_m(pos, quat)
    assert d.min() > -t.spec.env.collision_tolerance_mm * 1e-3


def test_nominal_path_transformed_to_a_measured_part_pose():
    t = task("connector_insertion")
    path = t.nominal_path()
    T_world_part = pose_to_matrix([0.4, -0.2, 0.1], [0.0, 0.0, 30.0])
    w = path.transformed(T_world_part)
    assert w.frame == "world" and len(w) == len(path)
    np.testing.assert_allclose(w.poses(), T_world_part @ path.poses(), atol=1e-12)
    # The assembled tip sits at the measured part pose offset by the socket depth along the part's z.
    np.testing.assert_allclose(w.positions_m[-1], [0.4, -0.2, 0.1 - 0.010], atol=1e-12)


def test_rollout_reversal_order():
    t = task("peg_in_hole")
    net = load_policy(t.policy_path, t.name)
    goal = np.array([0.005, -0.004, 0.042])
    rec = run_episodes(t, net, 1, goals_m=goal[None], record=True)
    path = nominal_from_rollout(t, net, "x", goal_m=goal)
    moved = rec["pos_m"][: int(rec["steps"][0]) + 1, 0]
    moved = moved[np.r_[True, np.linalg.norm(np.diff(moved, axis=0), axis=1) > 0]][::-1]  # blocked steps dropped
    # Every visited pose appears, in reverse order (corner-cutting segments may add L-shaped waypoints).
    idx = [int(np.argmin(np.linalg.norm(path.positions_m - p, axis=1))) for p in moved]
    np.testing.assert_allclose(path.positions_m[idx], moved, atol=1e-15)
    assert idx == sorted(idx) and idx[0] == 0 and idx[-1] == len(path) - 1


def test_learn_and_check_policy_cli(tmp_path, cli):
    import json

    out = tmp_path / "run"
    r = cli("learn", "peg_in_hole", "--frames", "2048", "--n-envs", "64", "--frames-per-batch", "1024",
            "--minibatch-size", "512", "--epochs", "1", "--out", str(out), "--json")
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout[r.stdout.index("{"):])
    assert summary["frames"] == 2048 and (out / "policy.pt").is_file() and (out / "checkpoint.pt").is_file()
    # An untrained policy does not reach the goal: no nominal path, and a warning says why.
    assert summary["nominal"] is None and "no nominal path written" in r.stderr
    # A second run into the same folder must not silently overwrite it.
    before = (out / "checkpoint.pt").read_bytes()
    r = cli("learn", "peg_in_hole", "--frames", "2048", "--out", str(out))
    assert r.exit_code == 2 and "--resume" in r.output and (out / "checkpoint.pt").read_bytes() == before

    r = cli("check-policy", "peg_in_hole", "--episodes", "20", "--seed", "3", "--json")
    assert r.exit_code == 0
    stats = json.loads(r.stdout)
    assert {"task", "episodes", "success_rate", "collision_rate", "mean_steps"} <= set(stats)
    assert stats["episodes"] == 20 and stats["success_rate"] == 1.0 and stats["collision_rate"] == 0.0


def test_lean_collector_log_prob_matches_the_torchrl_actor():
    from agile_learning.collect import LeanCollector
    from agile_learning.ppo import build_modules

    t = task("peg_in_hole")
    cfg = small(t, frames=2048)
    col = LeanCollector(t, 16, 8, seed=0)
    net, actor, _ = build_modules(col.obs_dim, col.act_dim, cfg)
    with torch.no_grad():
        net.body[-1].weight.normal_(0, 0.3)  # a policy that moves, so episodes end inside the batch
    data = col.collect(net)
    assert data.batch_size == torch.Size([16, 8])
    # The log-prob written during collection is the one ClipPPOLoss recomputes from the actor (ratio 1).
    with torch.no_grad():
        dist = actor.get_dist(data.select("observation").clone())
        np.testing.assert_allclose(dist.log_prob(data["action"]), data["sample_log_prob"], rtol=1e-5, atol=1e-5)
    # Consecutive steps chain: the next observation is the following observation unless the episode ended.
    done = data["next", "done"][..., 0]
    same = torch.isclose(data["next", "observation"][:, :-1], data["observation"][:, 1:]).all(-1)
    assert same[~done[:, :-1]].all()


def test_frames_are_rounded_to_whole_env_steps_and_never_overshoot(tmp_path):
    from agile_learning.ppo import planned_frames

    t = task("peg_in_hole")
    cfg = small(t, frames=3000)  # 64 envs x 32 steps per batch: 2048 + a shortened 1024 batch
    assert planned_frames(cfg) == 3008 and planned_frames(cfg, 4096) == 4096
    res = train(t, cfg, tmp_path, seed=0, eval_every=0, write_nominal=False)
    assert [r["frames"] for r in res.history] == [2048, 3008]
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=True)["frames"] == 3008


def test_learn_cli_refuses_frames_0_and_reports_nothing_to_train_on_resume(tmp_path, cli):
    out = tmp_path / "run"
    r = cli("learn", "peg_in_hole", "--frames", "0", "--out", str(out))
    assert r.exit_code == 2 and "--frames 0" in r.output and not out.exists()
    args = ["--n-envs", "64", "--frames-per-batch", "1024", "--minibatch-size", "512", "--epochs", "1", "--out", str(out)]
    r = cli("learn", "peg_in_hole", "--frames", "2048", "--eval-every", "1", *args)
    assert r.exit_code == 0, r.output
    # Not a terminal: plain progress lines, ending exactly at the total.
    lines = [ln for ln in r.stdout.splitlines() if "/2,048 frames" in ln]
    assert lines and lines[0].startswith("peg_in_hole: 1,024/2,048 frames") and "2,048/2,048 frames" in lines[-1]
    assert "trained 2,048 frames" in r.stdout
    assert "divisible" not in r.output  # TorchRL's frames_per_batch warning no longer leaks
    before = (out / "checkpoint.pt").read_bytes()
    r = cli("learn", "peg_in_hole", "--resume", "--frames", "1500", *args)
    assert r.exit_code == 0 and "already has 2,048 frames" in r.stdout and "nothing to train" in r.stdout
    assert "trained" not in r.stdout and (out / "checkpoint.pt").read_bytes() == before
    # Resuming further: the progress continues from the checkpoint's frame count.
    r = cli("learn", "peg_in_hole", "--resume", "--frames", "3072", "--eval-every", "1", *args)
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.stdout.splitlines() if "/3,072 frames" in ln]
    assert lines == [lines[0]] and lines[0].startswith("peg_in_hole: 3,072/3,072 frames")
    assert "trained 1,024 frames" in r.stdout and "3,072 frames" in r.stdout


def _start_learning(out: Path, frames: int = 50_000_000):
    import subprocess
    import sys

    agile = Path(sys.executable).with_name("agile")
    cmd = [str(agile), "learn", "peg_in_hole", "--frames", str(frames), "--n-envs", "64", "--frames-per-batch", "1024",
           "--minibatch-size", "512", "--epochs", "1", "--eval-every", "0", "--out", str(out)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=PROJECT)


def _wait_for_checkpoint(proc, path: Path, min_frames: int, timeout_s: float = 120.0) -> None:
    import time

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        assert proc.poll() is None, proc.communicate()
        if path.is_file():
            try:
                if torch.load(path, weights_only=True)["frames"] >= min_frames:
                    return
            except Exception:  # noqa: BLE001 - a half-visible file would be a bug, but the rename is atomic
                raise
        time.sleep(0.1)
    proc.kill()
    raise AssertionError("no checkpoint written in time")


@pytest.mark.slow
def test_sigint_writes_a_checkpoint_and_exits_130(tmp_path):
    import signal

    proc = _start_learning(tmp_path)
    _wait_for_checkpoint(proc, tmp_path / "checkpoint.pt", 1024)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err
    ck = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert ck["frames"] >= 1024 and ck["frames"] % 1024 == 0
    assert load_policy(tmp_path / "policy.pt", "peg_in_hole").obs_dim == 6


@pytest.mark.slow
def test_sigkill_at_a_random_moment_leaves_a_resumable_checkpoint(tmp_path, cli):
    import random
    import time

    proc = _start_learning(tmp_path)
    _wait_for_checkpoint(proc, tmp_path / "checkpoint.pt", 1024)
    time.sleep(random.uniform(0.0, 2.0))  # anywhere in a batch: collecting, updating or saving
    proc.kill()
    proc.communicate()
    ck = torch.load(tmp_path / "checkpoint.pt", weights_only=True)  # loadable, whatever moment it died
    done = int(ck["frames"])
    assert done >= 1024 and done % 1024 == 0
    r = cli("learn", "peg_in_hole", "--resume", "--frames", str(done + 2048), "--n-envs", "64",
            "--frames-per-batch", "1024", "--minibatch-size", "512", "--epochs", "1", "--eval-every", "0",
            "--out", str(tmp_path), "--json")
    assert r.exit_code == 0, r.output
    import json

    summary = json.loads(r.stdout[r.stdout.index("{"):])
    assert summary["frames"] == done + 2048 and summary["frames_trained"] == 2048
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=True)["frames"] == done + 2048
    steps = _csv_steps(tmp_path / "logs" / "scalars" / "reward.csv")
    assert steps == sorted(set(steps)) and steps[-2:] == [done + 1024, done + 2048]
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("entropy_coeff", [0.001, 0.0])
def test_plain_tensor_loss_is_clip_ppo_loss_bit_for_bit(entropy_coeff):
    # train() computes the values for TorchRL's GAE with the critic's module and the PPO loss
    # from plain tensors (clip_ppo_loss); both must equal TorchRL's own path exactly, gradients too.
    from tensordict import TensorDict
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value import GAE

    from agile_learning.collect import LeanCollector
    from agile_learning.ppo import build_modules, clip_ppo_loss

    t = task("peg_in_hole")
    cfg = small(t, frames=2048, entropy_coeff=entropy_coeff)
    torch.manual_seed(0)
    col = LeanCollector(t, 64, 16, seed=0)
    net, actor, critic = build_modules(col.obs_dim, col.act_dim, cfg)
    with torch.no_grad():
        net.body[-1].weight.normal_(0, 0.3)
        critic.module[-1].weight.normal_(0, 0.3)
    data = col.collect(net)
    data["next"].set("reward", data["next", "reward"] * cfg.reward_scale)
    ref = data.clone()
    with torch.no_grad():
        GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=critic, average_gae=False)(ref)
        data.set("state_value", critic.module(data["observation"]))
        data["next"].set("state_value", critic.module(data["next", "observation"]))
        GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=None, average_gae=False)(data)
    for key in ("advantage", "value_target"):
        assert torch.equal(data[key], ref[key]), key
    loss = ClipPPOLoss(actor, critic, clip_epsilon=cfg.clip_epsilon, entropy_bonus=entropy_coeff > 0,
                       entropy_coeff=entropy_coeff, critic_coeff=cfg.critic_coeff, loss_critic_type="l2",
                       normalize_advantage=True)
    loss.set_keys(sample_log_prob="sample_log_prob")
    params = list(loss.parameters())
    keys = ["observation", "action", "sample_log_prob", "advantage", "value_target"]
    flat = data.select(*keys).reshape(-1)
    for idx in torch.randperm(flat.numel()).split(256)[:3]:
        out = loss(flat[idx])
        expected = out["loss_objective"] + out["loss_critic"] + out.get("loss_entropy", 0.0)
        mb = TensorDict({k: flat[k][idx] for k in keys}, batch_size=[len(idx)])
        got = clip_ppo_loss(loss, net, critic.module, *(mb[k] for k in keys))
        assert torch.equal(got, expected)
        g_exp = torch.autograd.grad(expected, params)
        g_got = torch.autograd.grad(got, params)
        assert all(torch.equal(a, b) for a, b in zip(g_got, g_exp))


def test_checkpoints_at_most_every_save_every_s_and_csv_rows_follow_them(tmp_path, monkeypatch):
    import agile_learning.ppo as ppo

    t = task("peg_in_hole")
    saves = []
    real = ppo.atomic_torch_save
    monkeypatch.setattr(ppo, "atomic_torch_save", lambda obj, path: saves.append(obj["frames"]) or real(obj, path))
    monkeypatch.setattr(ppo, "SAVE_EVERY_S", 1e9)
    res = train(t, small(t, frames=4 * 2048), tmp_path, seed=0, eval_every=0, write_nominal=False)
    assert [r["frames"] for r in res.history] == [2048, 4096, 6144, 8192]
    assert saves == [0, 8192]  # the first one before any batch, then only the last batch
    assert _csv_steps(tmp_path / "logs" / "scalars" / "reward.csv") == [2048, 4096, 6144, 8192]
    monkeypatch.setattr(ppo, "SAVE_EVERY_S", 0.0)
    saves.clear()
    train(t, small(t, frames=6 * 2048), tmp_path, seed=0, resume=True, eval_every=0, write_nominal=False)
    assert saves == [10240, 12288]  # every batch
    assert _csv_steps(tmp_path / "logs" / "scalars" / "reward.csv") == [2048 * i for i in range(1, 7)]


def test_exploration_floor_holds_a_run_that_succeeds_rarely_not_only_one_that_never_does():
    """After STALL_FRAMES without a batch at RELEASE_SUCCESS the scale is held up; a batch at it releases it for good.

    A run at a few per cent success (the mean stuck in the dead band along one axis, goals straight above still
    reached) is stalled too: the rule that only counted zero successes let one train 2 M frames at 2 %.
    """
    from agile_learning.policy import GaussianPolicyNet
    from agile_learning.ppo import RELEASE_SUCCESS, STALL_FRAMES, STALL_STD, _explore

    net = GaussianPolicyNet(6, 3, [8])
    _explore(net, {"success_rate": 0.05}, STALL_FRAMES - 1)
    assert float(net.std_min) < STALL_STD and not bool(net.explored)  # too early to call it stalled
    _explore(net, {"success_rate": 0.05}, STALL_FRAMES)
    assert float(net.std_min) == pytest.approx(STALL_STD) and not bool(net.explored)
    _explore(net, {"success_rate": RELEASE_SUCCESS}, STALL_FRAMES + 1)
    assert float(net.std_min) < STALL_STD and bool(net.explored)
    _explore(net, {"success_rate": 0.0}, 10 * STALL_FRAMES)  # once explored, never again
    assert float(net.std_min) < STALL_STD

    early = GaussianPolicyNet(6, 3, [8])
    _explore(early, {"success_rate": 0.5}, 1)  # a run that learns quickly never gets the floor
    _explore(early, {"success_rate": 0.0}, STALL_FRAMES)
    assert bool(early.explored) and float(early.std_min) < STALL_STD


@pytest.mark.parametrize("option,value,rule", [("--lr", "-1", "must be > 0"), ("--lr", "nan", "must be a finite number > 0"),
                                               ("--n-envs", "0", "must be > 0"),
                                               ("--entropy-coeff", "-1", "must be >= 0"),
                                               ("--init-std", "0", "must be > 0")])
def test_bad_ppo_override_is_one_line_naming_the_option(option, value, rule, tmp_path, cli):
    out = tmp_path / "run"
    r = cli("learn", "peg_in_hole", "--frames", "3000", "--out", str(out), option, value)
    assert r.exit_code == 2 and r.output.strip() == f"error: {option} {value}: {rule}", r.output
    assert not out.exists()


@pytest.mark.parametrize("under", ["", "sub"])
def test_out_that_is_a_file_is_refused_before_training(under, tmp_path, cli):
    afile = tmp_path / "afile"
    afile.write_text("keep")
    out = afile / under if under else afile
    r = cli("learn", "peg_in_hole", "--frames", "3000", "--out", str(out))
    assert r.exit_code == 2 and r.output.count("\n") == 1, r.output
    assert r.output.startswith(f"error: --out {out}: not a directory") and afile.read_text() == "keep"


def test_a_member_that_raises_is_reported_not_called_missing(cli):
    from agile_core.registry import default_registry

    class Broken(AssemblyTask):
        @property
        def ppo(self):
            return self.spec.no_such_section  # a plugin bug: AttributeError inside the property

    reg = default_registry()
    reg.tasks["peg_in_hole"] = Broken(PROJECT / "tasks" / "peg_in_hole")
    r = cli("learn", "peg_in_hole", "--frames", "3000")
    assert r.exit_code == 1 and r.output.count("\n") == 1, r.output
    assert "reading 'ppo' raised AttributeError" in r.output and "no_such_section" in r.output
    assert "lacks" not in r.output

    class Lacking:
        name = "peg_in_hole"

    reg.tasks["peg_in_hole"] = Lacking()
    r = cli("learn", "peg_in_hole", "--frames", "3000")
    assert r.exit_code == 1 and "is not learnable" in r.output and "ppo" in r.output, r.output
    assert "data_dir" in r.output and " name" not in r.output.split("members")[1]  # annotated members too

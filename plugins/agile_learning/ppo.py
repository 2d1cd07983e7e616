"""PPO with TorchRL: a lean rollout + GAE + ClipPPOLoss, Gaussian actor and value MLP.

:func:`train` is what ``agile learn`` runs. It writes into ``out_dir``:
``checkpoint.pt`` (atomically, after a batch, at most every ``SAVE_EVERY_S``
seconds and always after the last one: networks, optimizer, frame count, RNG
state), ``policy.pt`` (the actor only, with the checkpoint), the CSV curves
under ``logs/`` (the rows of the batches a checkpoint holds, written after it)
and finally ``nominal.npz``. ``resume=True`` continues from the checkpoint with
the frame count it had reached; a run killed with SIGKILL loses at most the
batches of the last ``SAVE_EVERY_S`` seconds.
"""

from __future__ import annotations

import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import torch
import torch.nn.functional as F
from tensordict.nn import TensorDictModule
from torchrl._utils import _standardize
from torchrl.modules import IndependentNormal, ProbabilisticActor, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from torchrl.record.loggers.csv import CSVLogger

from agile_core.errors import AgileError, ConfigError
from agile_learning.collect import LeanCollector
from agile_learning.policy import (
    GaussianPolicyNet,
    _reason,
    atomic_torch_save,
    file_sha256,
    mlp,
    save_policy,
)
from agile_learning.rollout import nominal_from_rollout, policy_stats
from agile_core.task_file import PPOSettings

CHECKPOINT = "checkpoint.pt"
POLICY = "policy.pt"
NOMINAL = "nominal.npz"
# The checkpoint (and policy.pt) is written at most this often during training, and always
# after the last batch, on SIGINT and when ``stop_at`` is met: writing both after every
# 8k-frame peg batch was 0.3 s of a 12 s, 262k-frame run.
SAVE_EVERY_S = 5.0


class TrainingInterrupted(AgileError):
    """SIGINT (Ctrl-C) during training; the checkpoint of the last finished batch is on disk."""

    def __init__(self, message: str, frames: int):
        super().__init__(message)
        self.frames = frames


def planned_frames(cfg: PPOSettings, frames_done: int = 0) -> int:
    """Frames a run of ``cfg`` ends with: ``cfg.frames`` rounded up to whole steps of all envs.

    Batches hold ``frames_per_batch // n_envs`` steps of every env; the last
    one is shortened so the run stops at the first multiple of ``n_envs``
    at or above ``cfg.frames`` (and at ``frames_done`` if that is already
    past it).
    """
    if cfg.frames <= frames_done:
        return frames_done
    return frames_done + -(-(cfg.frames - frames_done) // cfg.n_envs) * cfg.n_envs


@dataclass
class TrainResult:
    frames: int
    wall_s: float  # all runs of this checkpoint
    run_wall_s: float = 0.0  # this call only
    history: list[dict] = field(default_factory=list)  # one row per batch
    out_dir: Path | None = None
    nominal_error: str | None = None  # why no nominal path was written (policy not good enough yet)


def build_modules(obs_dim: int, act_dim: int, cfg: PPOSettings):
    """(policy net, TorchRL actor, TorchRL critic); the actor wraps the policy net's parameters.

    The actor is an :class:`IndependentNormal` over the action, clipped by
    the env (:class:`GaussianPolicyNet`, ``squash="clip"``): its log-prob and
    entropy are closed-form, where the tanh-normal needed a Monte-Carlo
    entropy and an ``atanh`` per evaluation.
    """
    net = GaussianPolicyNet(obs_dim, act_dim, cfg.hidden, cfg.init_std)
    actor = ProbabilisticActor(
        TensorDictModule(net, in_keys=["observation"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        distribution_kwargs={"tanh_loc": False},
        return_log_prob=True,
        log_prob_key="sample_log_prob",
    )
    critic = ValueOperator(mlp(obs_dim, cfg.hidden, 1), in_keys=["observation"])
    return net, actor, critic


# Exploration that has stalled: after STALL_FRAMES in which no batch succeeded in RELEASE_SUCCESS of its
# episodes, the policy has usually settled on standing still inside the dead band in some direction -- every
# probing move in the latched socket is blocked (-10 each), or a sideways move in the hole was, so the mean
# never leaves the band along that axis and only goals straight above are reached -- and a small scale never
# leaves the band again. Its scale is then held at >= STALL_STD until a batch succeeds in RELEASE_SUCCESS of
# its episodes. (Counting only runs with no success at all missed the second kind: an imported pin-in-hole,
# seed 0, stayed at 2 % held-out success for 2 M frames with y never moved; docs/performance.md.)
STALL_FRAMES = 500_000
STALL_STD = 0.3
RELEASE_SUCCESS = 0.1
_NO_FLOOR = 1e-4


def clip_ppo_loss(loss: ClipPPOLoss, net: GaussianPolicyNet, value_net: torch.nn.Module, observation: torch.Tensor,
                  action: torch.Tensor, sample_log_prob: torch.Tensor, advantage: torch.Tensor,
                  value_target: torch.Tensor) -> torch.Tensor:
    """``loss_objective + loss_critic + loss_entropy`` of ``loss(td)`` for one minibatch, bit for bit, from plain tensors.

    The same operations in the same order as :class:`ClipPPOLoss`'s forward
    for the way :func:`train` configures it (standardized advantage, clipped
    ratio, analytic entropy of the :class:`IndependentNormal`, squared-error
    critic, mean reduction), without the TensorDict bookkeeping and the
    logging-only outputs (ESS, KL, clip fraction) around them: the value and
    its gradients equal TorchRL's exactly
    (``tests/test_learning.py::test_plain_tensor_loss_is_clip_ppo_loss_bit_for_bit``).
    ``value_net`` is the critic's module (``ValueOperator.module``).
    """
    advantage = _standardize(advantage)
    loc, scale = net(observation)
    dist = IndependentNormal(loc, scale, tanh_loc=False)
    log_weight = (dist.log_prob(action) - sample_log_prob).unsqueeze(-1)
    gain1 = log_weight.exp() * advantage
    gain2 = log_weight.clamp(*loss._clip_bounds).exp() * advantage
    gain = torch.stack([gain1, gain2], -1).min(dim=-1).values
    total = (-gain).mean()
    total = total + (loss.critic_coeff * F.mse_loss(value_target, value_net(observation), reduction="none")).mean()
    if loss.entropy_bonus:
        total = total + (-loss.entropy_coeff * dist.entropy().unsqueeze(-1)).mean()
    return total


def _explore(net: GaussianPolicyNet, row: dict, frames_done: int) -> None:
    """Raise or release the exploration floor ``net.std_min`` after a batch (the state lives in the net)."""
    if bool(net.explored):
        return
    if row["success_rate"] >= RELEASE_SUCCESS:
        net.std_min.fill_(_NO_FLOOR)
        net.explored.fill_(True)
    elif frames_done >= STALL_FRAMES and float(net.std_min) <= _NO_FLOOR:
        net.std_min.fill_(STALL_STD)


def _checkpoint(task: str, frames: int, net, critic, optim, cfg: PPOSettings, seed: int, wall_s: float) -> dict:
    return {
        "format": "agile-checkpoint-1",
        "task": task,
        "frames": int(frames),
        "wall_s": float(wall_s),
        "seed": int(seed),
        "ppo": cfg.model_dump(),
        "actor": net.state_dict(),
        "critic": critic.state_dict(),
        "optim": optim.state_dict(),
        "torch_rng": torch.get_rng_state(),
    }


def load_checkpoint(path: Path, task: str) -> dict:
    obj = _load_ckpt(path)
    if obj.get("task") != task:
        raise ConfigError(f"{path}: checkpoint is for task '{obj.get('task')}', not '{task}'")
    return obj


def _load_ckpt(path: Path) -> dict:
    path = Path(path)
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001
        raise ConfigError(f"{path}: corrupt or unreadable checkpoint ({_reason(exc)})") from None
    if not isinstance(obj, dict) or obj.get("format") != "agile-checkpoint-1":
        raise ConfigError(f"{path}: not an agile checkpoint (missing format 'agile-checkpoint-1')")
    return obj


@contextmanager
def _deferred_sigint():
    """SIGINT sets a flag the loop checks after each checkpoint, instead of raising inside torch/tensordict.

    A KeyboardInterrupt raised mid-update lands in library context managers (tensordict's
    ``to_module`` exit turns it into a RuntimeError); deferring it to the batch boundary keeps the
    checkpoint consistent. A second Ctrl-C interrupts at once.
    """
    flag = {"requested": False}
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        if flag["requested"]:
            raise KeyboardInterrupt
        flag["requested"] = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def train(
    task,
    cfg: PPOSettings,
    out_dir: Path,
    seed: int = 0,
    resume: bool = False,
    eval_every: int = 5,
    eval_episodes: int = 200,
    on_batch: Callable[[dict], None] | None = None,
    write_nominal: bool = True,
    stop_at: tuple[float, float] | None = None,
    collector_workers: int = 0,
    ray_address: str | None = None,
) -> TrainResult:
    """Train ``task`` with PPO up to ``planned_frames(cfg)`` frames in total (counting resumed ones).

    ``on_batch(row)`` is called after every batch with the logged numbers
    (frames, reward, success_rate, ...), e.g. to drive a progress bar.
    ``stop_at=(success, collision)`` ends training at the first deterministic
    evaluation that meets both (used by the benchmarks). ``collector_workers``
    > 0 steps the envs in TorchRL ``RayCollector`` workers instead of the
    lean in-process rollout (:mod:`agile_learning.scale`). A KeyboardInterrupt
    (SIGINT) raises :class:`TrainingInterrupted` after making sure the
    checkpoint of the last finished batch is on disk. A plain function of
    picklable arguments, so it can run in a worker process.
    """
    out_dir = Path(out_dir)
    ckpt_path = out_dir / CHECKPOINT
    torch.manual_seed(seed)
    # Small MLPs: one thread is faster than two fighting over the env's core.
    torch.set_num_threads(1)
    steps = max(1, cfg.frames_per_batch // cfg.n_envs)  # per env and batch
    collector = LeanCollector(task, cfg.n_envs, steps, seed)
    net, actor, critic = build_modules(collector.obs_dim, collector.act_dim, cfg)
    loss = ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=cfg.clip_epsilon,
        entropy_bonus=cfg.entropy_coeff > 0,
        entropy_coeff=cfg.entropy_coeff,
        critic_coeff=cfg.critic_coeff,
        # Squared error: the +1000 goal reward (x reward_scale) is a large target that
        # smooth-L1's capped gradient learns slowly.
        loss_critic_type="l2",
        normalize_advantage=True,
    )
    loss.set_keys(sample_log_prob="sample_log_prob")
    # The values come from the critic's module directly (the same numbers TorchRL's vmapped call
    # gives, at a third of its cost); TorchRL's GAE does the recursion.
    gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=None, average_gae=False)
    optim = torch.optim.Adam(loss.parameters(), lr=cfg.lr)

    frames_done, wall_before = 0, 0.0
    if resume:
        if not ckpt_path.is_file():
            raise ConfigError(f"{ckpt_path}: no checkpoint to resume from; run without --resume first")
        ck = load_checkpoint(ckpt_path, task.name)
        try:
            net.load_state_dict(ck["actor"])
            critic.load_state_dict(ck["critic"])
            optim.load_state_dict(ck["optim"])
        except (RuntimeError, KeyError, ValueError) as exc:
            raise ConfigError(
                f"{ckpt_path}: checkpoint does not fit these settings ({str(exc).splitlines()[0][:120]}); "
                "use the same --hidden as the original run"
            ) from None
        torch.set_rng_state(ck["torch_rng"])
        frames_done, wall_before = int(ck["frames"]), float(ck["wall_s"])
        collector.reseed(seed + frames_done)

    result = TrainResult(frames=frames_done, wall_s=wall_before, out_dir=out_dir)
    end = planned_frames(cfg, frames_done)
    t0 = time.perf_counter()
    saved = {"frames": frames_done, "wall_s": wall_before, "at": t0}

    def save(frames: int, wall: float) -> None:
        atomic_torch_save(_checkpoint(task.name, frames, net, critic, optim, cfg, seed, wall), ckpt_path)
        save_policy(out_dir / POLICY, task.name, net, frames)
        saved.update(frames=frames, wall_s=wall, at=time.perf_counter())

    pending: list[dict] = []  # rows of the batches since the last checkpoint

    def flush(frames: int, wall: float) -> None:
        # Checkpoint first, then its CSV rows: a kill in between loses log rows, never logs
        # frames the checkpoint does not have (which --resume would log again).
        save(frames, wall)
        for row in pending:
            for k, v in row.items():
                if k != "frames":
                    logger.log_scalar(k, v, step=row["frames"])
        pending.clear()

    sigint = _deferred_sigint()
    interrupt = sigint.__enter__()
    try:
        for stale in out_dir.glob(".*.tmp"):  # left by a run killed while saving
            stale.unlink(missing_ok=True)
        if end > frames_done:
            logger = CSVLogger(exp_name="logs", log_dir=str(out_dir))
            if not ckpt_path.is_file():
                save(frames_done, wall_before)  # an interrupted first batch still leaves a loadable checkpoint
            params = list(loss.parameters())
            keys = ["observation", "action", "sample_log_prob", "advantage", "value_target"]
            batch_i = 0
            remote = None
            if collector_workers:  # TorchRL's RayCollector steps the envs remotely; the learner stays here
                from torchrl.envs.utils import ExplorationType

                from agile_learning.scale import ray_collector

                remote = ray_collector(task, cfg, actor, seed=seed + frames_done, frames_per_batch=cfg.frames_per_batch,
                                       total_frames=end - frames_done, workers=collector_workers,
                                       exploration_type=ExplorationType.RANDOM, ray_address=ray_address)
                remote_batches = iter(remote)
            while frames_done < end:
                if remote is None:
                    data = collector.collect(net, steps=min(steps, (end - frames_done) // cfg.n_envs))
                else:
                    data = next(remote_batches, None)
                    if data is None:
                        break
                nxt = data.get("next")
                n_done = int(nxt.get("done").sum())
                row = {
                    "frames": frames_done + data.numel(),
                    "reward": float(nxt.get("reward").mean()),
                    "episodes": n_done,
                    "success_rate": float(nxt.get("success").sum()) / max(n_done, 1),
                    "blocked_rate": float(nxt.get("blocked").float().mean()),
                    "std": float(data.get("scale").mean()),
                }
                nxt.set("reward", nxt.get("reward") * cfg.reward_scale)
                with torch.no_grad():
                    data.set("state_value", critic.module(data.get("observation")))
                    nxt.set("state_value", critic.module(nxt.get("observation")))
                    gae(data)
                # One (frames, columns) tensor: a minibatch is one gather, split into its columns.
                cols = [data.get(k).reshape(data.numel(), -1) for k in keys]
                table = torch.cat(cols, dim=1)
                widths = [c.shape[1] for c in cols]
                n = table.shape[0]
                mb = min(cfg.minibatch_size, n)
                for _ in range(cfg.epochs):
                    perm = torch.randperm(n)
                    for start in range(0, n - mb + 1, mb):
                        # Contiguous columns: a reduction over a strided view (the advantage's mean and
                        # std) sums in another order and differs from TorchRL's in the last bits.
                        obs, act, logp, adv, target = (
                            c.contiguous() for c in table[perm[start : start + mb]].split(widths, dim=1)
                        )
                        total = clip_ppo_loss(loss, net, critic.module, obs, act, logp.squeeze(-1), adv, target)
                        optim.zero_grad()
                        total.backward()
                        torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
                        optim.step()
                if remote is not None:
                    remote.update_policy_weights_()
                frames_done += data.numel()
                batch_i += 1
                _explore(net, row, frames_done)
                wall = wall_before + time.perf_counter() - t0
                row["wall_s"] = wall
                if eval_every and (batch_i % eval_every == 0 or frames_done >= end):
                    ev = policy_stats(task, net, eval_episodes, seed=10_000 + batch_i)
                    row.update(eval_success=ev["success_rate"], eval_collision=ev["collision_rate"],
                               eval_steps=ev["mean_steps"])
                stop = bool(stop_at and row.get("eval_success", 0.0) >= stop_at[0]
                            and row.get("eval_collision", 1.0) <= stop_at[1])
                pending.append(row)
                if (interrupt["requested"] or stop or frames_done >= end
                        or time.perf_counter() - saved["at"] >= SAVE_EVERY_S):
                    flush(frames_done, wall)
                if interrupt["requested"]:
                    raise KeyboardInterrupt
                result.history.append(row)
                if on_batch:
                    on_batch(row)
                if stop:
                    break
            if saved["frames"] != frames_done:  # the remote collector ended early
                flush(frames_done, wall)
            if remote is not None:
                remote.shutdown()
            result.run_wall_s = time.perf_counter() - t0
            result.wall_s = wall_before + result.run_wall_s
        elif not (out_dir / POLICY).is_file():
            save_policy(out_dir / POLICY, task.name, net, frames_done)
    except KeyboardInterrupt:
        raise TrainingInterrupted(
            f"interrupted; checkpoint {ckpt_path} has {saved['frames']:,} frames; continue with --resume",
            saved["frames"],
        ) from None
    finally:
        sigint.__exit__(None, None, None)
    result.frames = frames_done
    if write_nominal:
        try:
            write_nominal_path(task, out_dir / POLICY, out_dir / NOMINAL)
        except ConfigError as exc:
            result.nominal_error = str(exc)
    return result


def write_nominal_path(task, policy_file: Path, nominal_file: Path) -> None:
    """Roll the policy in ``policy_file`` to the goal-cloud centre and save the reversed path."""
    from agile_learning.policy import load_policy

    net = load_policy(policy_file, task.name)
    try:
        path = nominal_from_rollout(task, net, file_sha256(policy_file))
    except RuntimeError as exc:
        raise ConfigError(f"{policy_file}: {exc}; train longer (--frames) before using it") from None
    path.save(nominal_file)


def first_reaching(history: list[dict], success: float = 0.95, collision: float = 0.05) -> dict | None:
    """The first logged batch whose deterministic evaluation met both targets."""
    for row in history:
        if row.get("eval_success", 0.0) >= success and row.get("eval_collision", 1.0) <= collision:
            return row
    return None


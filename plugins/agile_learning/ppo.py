"""PPO with TorchRL: Collector + GAE + ClipPPOLoss, tanh-normal actor and value MLP.

:func:`train` is what ``agile learn`` runs. It writes into ``out_dir``:
``checkpoint.pt`` (atomically, after every batch: networks, optimizer, frame
count, RNG state), ``policy.pt`` (the actor only), the CSV curves under
``logs/`` and finally ``nominal.npz``. ``resume=True`` continues from the
checkpoint with the frame count it had reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import torch
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector
from torchrl.envs.utils import ExplorationType
from torchrl.modules import ProbabilisticActor, TanhNormal, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from torchrl.record.loggers.csv import CSVLogger

from agile_core.errors import ConfigError
from agile_learning.env import AssemblyEnv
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


@dataclass
class TrainResult:
    frames: int
    wall_s: float
    history: list[dict] = field(default_factory=list)  # one row per batch
    out_dir: Path | None = None
    nominal_error: str | None = None  # why no nominal path was written (policy not good enough yet)


def build_modules(obs_dim: int, act_dim: int, cfg: PPOSettings):
    """(policy net, TorchRL actor, TorchRL critic) sharing the policy net's parameters."""
    net = GaussianPolicyNet(obs_dim, act_dim, cfg.hidden, cfg.init_std)
    actor = ProbabilisticActor(
        TensorDictModule(net, in_keys=["observation"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": -1.0, "high": 1.0},
        return_log_prob=True,
    )
    critic = ValueOperator(mlp(obs_dim, cfg.hidden, 1), in_keys=["observation"])
    return net, actor, critic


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
    """Train ``task`` with PPO for ``cfg.frames`` frames in total (counting resumed ones).

    ``on_batch(row)`` is called after every batch with the logged numbers
    (frames, reward, success_rate, ...), e.g. to drive a progress bar.
    ``stop_at=(success, collision)`` ends training at the first deterministic
    evaluation that meets both (used by the benchmarks).
    """
    out_dir = Path(out_dir)
    ckpt_path = out_dir / CHECKPOINT
    torch.manual_seed(seed)
    # Small MLPs: one thread is faster than two fighting over the env's core.
    torch.set_num_threads(1)
    env = AssemblyEnv(task, cfg.n_envs, seed)
    net, actor, critic = build_modules(env.core.obs_dim, env.core.action_dim, cfg)
    loss = ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=cfg.clip_epsilon,
        entropy_bonus=cfg.entropy_coeff > 0,
        entropy_coeff=cfg.entropy_coeff,
        critic_coeff=cfg.critic_coeff,
        loss_critic_type="smooth_l1",
        normalize_advantage=True,
    )
    gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=critic, average_gae=False)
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
        env.set_seed(seed + frames_done)

    result = TrainResult(frames=frames_done, wall_s=wall_before, out_dir=out_dir)
    remaining = cfg.frames - frames_done
    logger = CSVLogger(exp_name="logs", log_dir=str(out_dir))
    if remaining > 0:
        fpb = min(cfg.frames_per_batch, max(cfg.n_envs, remaining))
        fpb = max(cfg.n_envs, fpb - fpb % cfg.n_envs)
        if collector_workers:  # TorchRL's RayCollector steps the envs remotely; the learner stays here
            from agile_learning.scale import ray_collector

            collector = ray_collector(task, cfg, actor, seed=seed, frames_per_batch=fpb, total_frames=remaining,
                                      workers=collector_workers, exploration_type=ExplorationType.RANDOM,
                                      ray_address=ray_address)
        else:
            collector = Collector(
                env,
                actor,
                frames_per_batch=fpb,
                total_frames=remaining,
                exploration_type=ExplorationType.RANDOM,
                auto_register_policy_transforms=False,
            )
        t0 = time.perf_counter()
        batch_i = 0
        for data in collector:
            nxt = data.get("next")
            done = nxt.get("done")
            n_done = int(done.sum())
            row = {
                "frames": frames_done + data.numel(),
                "reward": float(nxt.get("reward").mean()),
                "episodes": n_done,
                "success_rate": float(nxt.get("success").sum()) / max(n_done, 1),
                "blocked_rate": float(nxt.get("blocked").float().mean()),
            }
            nxt.set("reward", nxt.get("reward") * cfg.reward_scale)
            with torch.no_grad():
                gae(data)
            flat = data.reshape(-1)
            n = flat.numel()
            mb = min(cfg.minibatch_size, n)
            for _ in range(cfg.epochs):
                perm = torch.randperm(n)
                for start in range(0, n - mb + 1, mb):
                    out = loss(flat[perm[start : start + mb]])
                    total = out["loss_objective"] + out["loss_critic"] + out.get("loss_entropy", torch.zeros(()))
                    optim.zero_grad()
                    total.backward()
                    torch.nn.utils.clip_grad_norm_(loss.parameters(), cfg.max_grad_norm)
                    optim.step()
            collector.update_policy_weights_()
            frames_done += data.numel()
            batch_i += 1
            wall = wall_before + time.perf_counter() - t0
            row.update(wall_s=wall, std=float(data.get("scale").mean()))
            if eval_every and (batch_i % eval_every == 0 or frames_done >= cfg.frames):
                ev = policy_stats(task, net, eval_episodes, seed=10_000 + batch_i)
                row.update(eval_success=ev["success_rate"], eval_collision=ev["collision_rate"],
                           eval_steps=ev["mean_steps"])
            for k, v in row.items():
                if k != "frames":
                    logger.log_scalar(k, v, step=row["frames"])
            atomic_torch_save(_checkpoint(task.name, frames_done, net, critic, optim, cfg, seed, wall), ckpt_path)
            save_policy(out_dir / POLICY, task.name, net, frames_done)
            result.history.append(row)
            if on_batch:
                on_batch(row)
            if stop_at and row.get("eval_success", 0.0) >= stop_at[0] and row.get("eval_collision", 1.0) <= stop_at[1]:
                break
        collector.shutdown()
        result.wall_s = wall_before + time.perf_counter() - t0
    elif not (out_dir / POLICY).is_file():
        save_policy(out_dir / POLICY, task.name, net, frames_done)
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


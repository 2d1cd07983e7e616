"""The policy network, its file format and the deterministic action.

A policy file is ``torch.save`` of a plain dict (task name, sizes, the actor
``state_dict``) so it loads with ``weights_only=True``: no pickled code runs.
Format 2 (clipped Gaussian) is written; format 1 (tanh-Gaussian) still loads.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

import torch
from torch import nn

from agile_core.errors import ConfigError

FORMAT = "agile-policy-2"
FORMATS = {"agile-policy-1": "tanh", "agile-policy-2": "clip"}  # file format -> squash
SQUASHES = ("clip", "tanh")


def mlp(n_in: int, hidden: list[int], n_out: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(n_in, h), nn.Tanh()]
        n_in = h
    layers.append(nn.Linear(n_in, n_out))
    return nn.Sequential(*layers)


class GaussianPolicyNet(nn.Module):
    """observation (..., obs_dim) -> (loc, scale) (..., act_dim) of the Gaussian the actions are drawn from.

    The scale depends on the state: the policy can explore widely in free
    space and stay precise inside a 0.1 mm fit. ``scale = softplus(raw + b)``
    with ``b`` chosen so that an untrained net has ``scale = init_std``,
    bounded below by the ``std_min`` buffer (the trainer raises it when
    exploration has stalled, see :mod:`agile_learning.ppo`).

    ``squash="clip"`` (what ``agile learn`` trains, file format 2): the
    Gaussian is over the action itself, the env clips it to [-1, 1] and the
    deterministic action is ``clamp(loc, -1, 1)``; log-prob and entropy are
    closed-form. ``squash="tanh"`` (format-1 files): a pre-tanh Gaussian,
    deterministic action ``tanh(loc)``.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int], init_std: float = 0.5, squash: str = "clip"):
        super().__init__()
        if squash not in SQUASHES:
            raise ConfigError(f"policy squash '{squash}': expected one of {', '.join(SQUASHES)}")
        self.obs_dim, self.act_dim, self.hidden, self.init_std = obs_dim, act_dim, list(hidden), float(init_std)
        self.squash = squash
        self.body = mlp(obs_dim, hidden, 2 * act_dim)
        self.register_buffer("scale_bias", torch.tensor(float(torch.log(torch.expm1(torch.tensor(init_std))))))
        self.register_buffer("std_min", torch.tensor(1e-4))
        self.register_buffer("explored", torch.tensor(False))  # the trainer's exploration floor is done with
        # Small last layer: the first actions are near zero, i.e. careful jogs.
        with torch.no_grad():
            self.body[-1].weight.mul_(0.01)
            self.body[-1].bias.zero_()

    def forward(self, observation: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        loc, raw = self.body(observation).chunk(2, dim=-1)
        return loc, torch.nn.functional.softplus(raw + self.scale_bias).clamp_min(self.std_min)

    @torch.no_grad()
    def act(self, observation: torch.Tensor) -> torch.Tensor:
        """Deterministic action in [-1, 1]: clamp(loc) (tanh(loc) for format-1 files)."""
        loc = self.body(observation)[..., : self.act_dim]
        return torch.tanh(loc) if self.squash == "tanh" else loc.clamp(-1.0, 1.0)


def policy_payload(task: str, net: GaussianPolicyNet, frames: int) -> dict:
    return {
        "format": FORMAT if net.squash == "clip" else "agile-policy-1",
        "task": task,
        "obs_dim": net.obs_dim,
        "act_dim": net.act_dim,
        "hidden": list(net.hidden),
        "init_std": net.init_std,
        "squash": net.squash,
        "frames": int(frames),
        "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
    }


def atomic_torch_save(obj, path: Path) -> None:
    """Write ``obj`` to ``path`` via a temp file + rename, so a crash never leaves half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def save_policy(path: Path, task: str, net: GaussianPolicyNet, frames: int) -> None:
    atomic_torch_save(policy_payload(task, net, frames), path)


def _reason(exc: BaseException) -> str:
    """A short reason for a failed torch.load: torch's own text is a multi-line essay."""
    text = str(exc)
    if "Weights only load failed" in text:
        return "not a torch file, truncated, or it contains pickled code"
    return f"{type(exc).__name__}: {text.strip().splitlines()[0][:120]}" if text.strip() else type(exc).__name__


def load_torch_file(path: Path, what: str) -> dict:
    """``torch.load(weights_only=True)`` with one-line errors naming the file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such {what} file")
    try:
        with warnings.catch_warnings():  # torch's notice about a foreign pickle protocol is noise in a CLI
            warnings.simplefilter("ignore")
            obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - corrupt, truncated or not a torch file
        raise ConfigError(f"{path}: corrupt or unreadable {what} ({_reason(exc)})") from None
    if not isinstance(obj, dict) or obj.get("format") not in FORMATS:
        raise ConfigError(f"{path}: not an agile {what} (missing format '{FORMAT}')")
    return obj


def load_policy(path: Path, task: str) -> GaussianPolicyNet:
    """The policy network stored in ``path``; it must have been trained for ``task``."""
    obj = load_torch_file(path, "policy")
    if obj.get("task") != task:
        raise ConfigError(f"{path}: policy was trained for task '{obj.get('task')}', not '{task}'")
    net = GaussianPolicyNet(int(obj["obs_dim"]), int(obj["act_dim"]), [int(h) for h in obj["hidden"]],
                            float(obj.get("init_std", 0.5)), FORMATS[obj["format"]])
    state = dict(obj["state_dict"])
    state.setdefault("std_min", torch.tensor(1e-4))  # format 1 had a fixed floor
    state.setdefault("explored", torch.tensor(True))
    try:
        net.load_state_dict(state)
    except (RuntimeError, KeyError) as exc:
        raise ConfigError(f"{path}: policy weights do not fit the network ({str(exc).splitlines()[0][:160]})") from None
    net.eval()
    return net


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()

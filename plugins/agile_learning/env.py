"""TorchRL ``EnvBase`` over :class:`KinematicBatch`: ``batch_size=[n_envs]``, CPU, float32.

Keys: ``observation`` (n, 6) tip position and goal offset in the part frame
(cm; screwing adds the thread-engaged flag, (n, 7)), ``action`` (n, k) in [-1, 1], ``reward`` (n, 1), ``done`` /
``terminated`` (goal reached) / ``truncated`` (max steps) (n, 1), plus
``success`` and ``blocked`` (n, 1) bool for the statistics. Partial resets
follow TorchRL's ``"_reset"`` mask, so the collector resets finished
episodes in place.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from agile_learning.kinematic import KinematicBatch


class AssemblyEnv(EnvBase):
    """Batched kinematic disassembly of one task (see :mod:`agile_learning.kinematic`)."""

    batch_locked = True

    def __init__(self, task, n_envs: int = 256, seed: int = 0, stagger: bool = True):
        super().__init__(batch_size=torch.Size([n_envs]), device="cpu")
        self.task = task
        self.core = KinematicBatch(task, n_envs, seed, stagger=stagger)
        n, k = n_envs, self.core.action_dim
        self.observation_spec = Composite(
            observation=Unbounded(shape=(n, self.core.obs_dim), dtype=torch.float32),
            success=Categorical(2, shape=(n, 1), dtype=torch.bool),
            blocked=Categorical(2, shape=(n, 1), dtype=torch.bool),
            shape=(n,),
        )
        self.action_spec = Bounded(-1.0, 1.0, shape=(n, k), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(n, 1), dtype=torch.float32)
        self.done_spec = Composite(
            done=Categorical(2, shape=(n, 1), dtype=torch.bool),
            terminated=Categorical(2, shape=(n, 1), dtype=torch.bool),
            truncated=Categorical(2, shape=(n, 1), dtype=torch.bool),
            shape=(n,),
        )
        self._false = torch.zeros((n, 1), dtype=torch.bool)

    def _set_seed(self, seed: int | None) -> None:
        self.core.rng = np.random.default_rng(seed)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(-1).numpy()
        self.core.reset(mask)
        f = self._false
        return TensorDict(
            {
                "observation": torch.from_numpy(self.core.observation()),
                "success": f.clone(),
                "blocked": f.clone(),
                "done": f.clone(),
                "terminated": f.clone(),
                "truncated": f.clone(),
            },
            batch_size=self.batch_size,
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        out = self.core.step(tensordict.get("action").numpy())
        term = torch.from_numpy(out["terminated"]).unsqueeze(-1)
        trunc = torch.from_numpy(out["truncated"]).unsqueeze(-1)
        return TensorDict(
            {
                "observation": torch.from_numpy(self.core.observation()),
                "reward": torch.from_numpy(out["reward"].astype(np.float32)).unsqueeze(-1),
                "success": term.clone(),
                "blocked": torch.from_numpy(out["blocked"]).unsqueeze(-1),
                "done": term | trunc,
                "terminated": term,
                "truncated": trunc,
            },
            batch_size=self.batch_size,
        )

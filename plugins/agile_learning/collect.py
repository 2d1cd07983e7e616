"""A lean on-policy rollout: the TorchRL actor over :class:`KinematicBatch`, straight into one TensorDict.

TorchRL's ``Collector`` steps an ``EnvBase`` through specs, ``step_mdp`` and
per-step TensorDicts; for a numpy env that steps 256 episodes in ~0.2 ms
that bookkeeping costs more than the env. Here the batch is written into
preallocated tensors and handed to TorchRL's GAE and PPO loss as the
TensorDict layout they expect (batch ``[n_envs, T]``, time last, the
post-step values under ``"next"``; on truncation ``("next", "observation")``
is the last observation before the reset, so GAE bootstraps from it).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict

from agile_learning.kinematic import KinematicBatch


class LeanCollector:
    """Collect ``steps`` steps of ``n`` parallel episodes per call with the stochastic policy."""

    def __init__(self, task, n_envs: int, steps: int, seed: int = 0):
        self.core = KinematicBatch(task, n_envs, seed, stagger=True)
        self.n, self.T = n_envs, steps
        d, k = self.core.obs_dim, self.core.action_dim
        self.obs_dim, self.act_dim = d, k
        self._obs = torch.from_numpy(self.core.observation())

    def reseed(self, seed: int) -> None:
        self.core.rng = np.random.default_rng(seed)

    @torch.no_grad()
    def collect(self, net, steps: int | None = None) -> TensorDict:
        """One batch: ``net(observation) -> (loc, scale)`` of the Gaussian; actions are sampled from it.

        Returns a TensorDict ``[n_envs, T]`` with observation, action,
        sample_log_prob, scale and next/{observation, reward, done, terminated,
        truncated, success, blocked}.
        """
        n, d, k = self.n, self.obs_dim, self.act_dim
        T = self.T if steps is None else steps
        obs = torch.empty(T, n, d)
        nobs = torch.empty(T, n, d)
        act = torch.empty(T, n, k)
        std = torch.empty(T, n, k)
        logp = torch.empty(T, n)
        rew = np.empty((T, n), dtype=np.float32)
        term = np.empty((T, n), dtype=bool)
        trunc = np.empty((T, n), dtype=bool)
        blocked = np.empty((T, n), dtype=bool)
        o = self._obs
        core = self.core
        for t in range(T):
            obs[t] = o
            loc, scale = net(o)
            eps = torch.randn_like(loc)
            a = loc + scale * eps
            # log N(a; loc, scale) summed over the action dims, from eps directly.
            lp = (-0.5 * eps.pow(2) - scale.log() - 0.5 * np.log(2 * np.pi)).sum(-1)
            if net.squash == "tanh":
                a = torch.tanh(a)
                lp = lp - torch.log1p(-a.pow(2).clamp_max(1 - 1e-6)).sum(-1)
            act[t] = a
            std[t] = scale
            logp[t] = lp
            out = core.step(a.numpy())
            nobs[t] = torch.from_numpy(core.observation())
            rew[t], term[t], trunc[t], blocked[t] = out["reward"], out["terminated"], out["truncated"], out["blocked"]
            done = out["terminated"] | out["truncated"]
            if done.any():
                core.reset(done)
                o = torch.from_numpy(core.observation())
            else:
                o = nobs[t]
        self._obs = o
        term_t = torch.from_numpy(term).T.unsqueeze(-1)
        trunc_t = torch.from_numpy(trunc).T.unsqueeze(-1)
        return TensorDict(
            {
                "observation": obs.transpose(0, 1),
                "action": act.transpose(0, 1),
                "sample_log_prob": logp.T,
                "scale": std.transpose(0, 1),
                "next": {
                    "observation": nobs.transpose(0, 1),
                    "reward": torch.from_numpy(rew).T.unsqueeze(-1),
                    "done": term_t | trunc_t,
                    "terminated": term_t,
                    "truncated": trunc_t,
                    "success": term_t,
                    "blocked": torch.from_numpy(blocked).T.unsqueeze(-1),
                },
            },
            batch_size=[n, T],
        )

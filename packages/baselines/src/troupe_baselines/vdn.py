"""Value Decomposition Networks (Sunehag et al. 2018): ``Q_tot`` is the sum of the agents' Q-values.

The sum is trained through the 1-step double-Q loss of the value-based family
(:meth:`ValueBasedAlgorithm.train`, EPyMARL's ``q_learner``) on the team reward.
"""

from __future__ import annotations

import dataclasses

import torch as th
from torch import nn

from troupe_baselines.common.value_based import ValueBasedAlgorithm, ValueBasedConfig


@dataclasses.dataclass
class VDNConfig(ValueBasedConfig):
    """VDN's hyperparameters: EPyMARL's (MLP agents of 64 units, lr 5e-4, epsilon annealed over 50k steps)."""


class VDNMixer(nn.Module):
    """``Q_tot = sum_i Q_i``: ``[..., n_agents] -> [..., 1]``."""

    def forward(self, agent_qs: th.Tensor, states: th.Tensor) -> th.Tensor:
        return agent_qs.sum(dim=-1, keepdim=True)


class VDN(ValueBasedAlgorithm):
    """VDN with EPyMARL's defaults: MLP agents of 64 units, lr 5e-4, epsilon annealed over 50k steps."""

    name = "vdn"
    config_class = VDNConfig

    def make_mixer(self, n_agents: int, state_dim: int) -> nn.Module:
        return VDNMixer()

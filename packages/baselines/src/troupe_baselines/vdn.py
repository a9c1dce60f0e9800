"""Value Decomposition Networks (Sunehag et al. 2018): ``Q_tot`` is the sum of the agents' Q-values."""

from __future__ import annotations

from torch import nn

from troupe_baselines.common.networks import VDNMixer
from troupe_baselines.common.value_based import ValueBasedAlgorithm


class VDN(ValueBasedAlgorithm):
    """VDN with EPyMARL's defaults: MLP agents of 64 units, lr 5e-4, epsilon annealed over 50k steps."""

    name = "vdn"

    def make_mixer(self, n_agents: int, state_dim: int) -> nn.Module:
        return VDNMixer()

"""QMIX (Rashid et al. 2018): a monotonic mixing network conditioned on the global state."""

from __future__ import annotations

from typing import Any, ClassVar

from torch import nn

from troupe_baselines.common.networks import QMixer
from troupe_baselines.common.value_based import ValueBasedAlgorithm


class QMIX(ValueBasedAlgorithm):
    """QMIX: GRU agents of 64 units, lr 5e-4, mixing embedding 32, hypernetworks of 2 layers.

    EPyMARL's current config uses MLP agents; with GRU agents (as the paper's runs)
    QMIX learned about three times more on LBF 8x8-2p-3f in 150k steps (see the
    package README), so GRU is the default here.
    """

    name = "qmix"
    defaults: ClassVar[dict[str, Any]] = {"use_rnn": True}

    def make_mixer(self, n_agents: int, state_dim: int) -> nn.Module:
        c = self.config
        return QMixer(n_agents, state_dim, c.mixing_embed_dim, c.hypernet_layers, c.hypernet_embed)

"""QMIX (Rashid et al. 2018): agent utilities mixed monotonically by hypernetworks of the global state.

``Q_tot(s, u) = w2(s) . elu(w1(s) Q(u) + b1(s)) + V(s)`` with the mixing
weights ``w1, w2`` the absolute values of hypernetwork outputs, so that
``dQ_tot / dQ_i >= 0`` and each agent's greedy action is the joint greedy
action's.  The mixer is trained through the 1-step double-Q loss of the
value-based family (:meth:`ValueBasedAlgorithm.train`, EPyMARL's ``q_learner``).
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import torch as th
from torch import nn
from torch.nn import functional as F

from troupe_baselines.common.config import hyperparameter
from troupe_baselines.common.value_based import ValueBasedAlgorithm, ValueBasedConfig


@dataclasses.dataclass
class QMIXConfig(ValueBasedConfig):
    """QMIX's hyperparameters: EPyMARL's, with GRU agents of 64 units (the paper's runs).

    EPyMARL's current config uses MLP agents; with GRU agents QMIX learned about
    three times more on LBF 8x8-2p-3f in 150k steps (see the package README).
    """

    use_rnn: bool = True
    mixing_embed_dim: int = hyperparameter(32, ge=1)  # width of the mixing network
    hypernet_layers: Literal[1, 2] = 2  # 2: a ReLU layer of hypernet_embed units inside each weight hypernetwork
    hypernet_embed: int = hyperparameter(64, ge=1)


class QMixer(nn.Module):
    """Monotonic mixing: ``[..., n_agents]`` agent values and ``[..., state_dim]`` states -> ``[..., 1]``."""

    def __init__(
        self,
        n_agents: int,
        state_dim: int,
        mixing_embed_dim: int = 32,
        hypernet_layers: int = 2,
        hypernet_embed: int = 64,
    ) -> None:
        super().__init__()
        if hypernet_layers not in (1, 2):
            raise ValueError(f"hypernet_layers must be 1 or 2, got {hypernet_layers!r}")
        self.n_agents, self.embed = n_agents, mixing_embed_dim

        def hyper(out: int) -> nn.Module:
            if hypernet_layers == 1:
                return nn.Linear(state_dim, out)
            return nn.Sequential(nn.Linear(state_dim, hypernet_embed), nn.ReLU(), nn.Linear(hypernet_embed, out))

        self.hyper_w1 = hyper(mixing_embed_dim * n_agents)
        self.hyper_w2 = hyper(mixing_embed_dim)
        self.hyper_b1 = nn.Linear(state_dim, mixing_embed_dim)
        self.value = nn.Sequential(nn.Linear(state_dim, mixing_embed_dim), nn.ReLU(), nn.Linear(mixing_embed_dim, 1))

    def forward(self, agent_qs: th.Tensor, states: th.Tensor) -> th.Tensor:
        lead = agent_qs.shape[:-1]
        qs = agent_qs.reshape(-1, 1, self.n_agents)
        s = states.reshape(-1, states.shape[-1])
        w1 = th.abs(self.hyper_w1(s)).view(-1, self.n_agents, self.embed)  # non-negative: monotonic in every Q_i
        b1 = self.hyper_b1(s).view(-1, 1, self.embed)
        hidden = F.elu(th.bmm(qs, w1) + b1)
        w2 = th.abs(self.hyper_w2(s)).view(-1, self.embed, 1)
        q_tot = th.bmm(hidden, w2) + self.value(s).view(-1, 1, 1)
        return q_tot.view(*lead, 1)


class QMIX(ValueBasedAlgorithm):
    """QMIX: GRU agents of 64 units, lr 5e-4, mixing embedding 32, hypernetworks of 2 layers."""

    name = "qmix"
    config_class = QMIXConfig

    def make_mixer(self, n_agents: int, state_dim: int) -> nn.Module:
        c = self.config
        return QMixer(n_agents, state_dim, c.mixing_embed_dim, c.hypernet_layers, c.hypernet_embed)

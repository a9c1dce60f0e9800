"""Independent Q-learning (Tan 1993; Papoudakis et al. section 2): every agent learns its own Q.

Each agent's Q-values are trained with the 1-step double-Q loss of the
value-based family (:meth:`ValueBasedAlgorithm.train`) with no mixer, on the
team reward by default (as the paper), or each on its own reward with
``common_reward=False``.
"""

from __future__ import annotations

import dataclasses

from troupe_baselines.common.config import OwnRewardsConfig
from troupe_baselines.common.value_based import ValueBasedAlgorithm, ValueBasedConfig


@dataclasses.dataclass
class IQLConfig(ValueBasedConfig, OwnRewardsConfig):
    """IQL's hyperparameters: EPyMARL's (GRU agents of 128 units, lr 3e-4, epsilon annealed over 200k steps)."""

    learning_rate: float = 3e-4
    hidden_dim: int = 128
    use_rnn: bool = True
    epsilon_anneal_time: int = 200_000


class IQL(ValueBasedAlgorithm):
    """IQL with EPyMARL's defaults: GRU agents of 128 units, lr 3e-4, epsilon annealed over 200k steps."""

    name = "iql"
    config_class = IQLConfig

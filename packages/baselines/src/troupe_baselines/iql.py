"""Independent Q-learning (Tan 1993; Papoudakis et al. section 2): every agent learns its own Q.

On the team reward by default (as the paper), or each on its own reward with ``common_reward=False``.
"""

from __future__ import annotations

from typing import Any, ClassVar

from troupe_baselines.common.value_based import ValueBasedAlgorithm


class IQL(ValueBasedAlgorithm):
    """IQL with EPyMARL's defaults: GRU agents of 128 units, lr 3e-4, epsilon annealed over 200k steps."""

    name = "iql"
    requires_common_reward = False  # independent learners: common_reward=False gives each its own reward
    defaults: ClassVar[dict[str, Any]] = {
        "learning_rate": 3e-4,
        "hidden_dim": 128,
        "use_rnn": True,
        "epsilon_anneal_time": 200_000,
    }

"""Acting with a categorical policy network (the actor-critics and MADDPG).

Exploration samples the masked policy (Gumbel-max with the model's generator,
the forward pass of MADDPG's hard Gumbel-softmax; MADDPG can mix in
epsilon-greedy random actions); evaluations sample it too,
as EPyMARL's controllers do, unless ``evaluation_greedy`` asks for its most
likely action; ``predict(deterministic=True)`` always takes that action,
``predict(evaluation=True)`` acts as evaluations do.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from troupe_baselines.common.distributions import categorical_actions, with_random_actions
from troupe_baselines.common.networks import AgentNetwork


class StochasticPolicyMixin:
    """``_actions_from`` a ``policy`` network's logits, with ``config.evaluation_greedy``."""

    policy: AgentNetwork
    config: Any
    rng: np.random.Generator

    @property
    def exploration_epsilon(self) -> float:
        """The chance that an exploring agent takes a uniformly random available action instead (none here)."""
        return 0.0

    def _actions_from(self, logits: np.ndarray, avail: np.ndarray, mode: str) -> np.ndarray:
        greedy = mode == "greedy" or (mode == "evaluate" and self.config.evaluation_greedy)
        actions = categorical_actions(logits, avail, self.rng, sample=not greedy)
        if mode == "explore":
            actions = with_random_actions(actions, avail, self.exploration_epsilon, self.rng)
        return actions

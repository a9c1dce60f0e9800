"""Independent A2C (Papoudakis et al. section 2): each agent an actor and a critic on its own observation.

The A2C update, which Central-V shares: the critic ``V`` regresses on
n-step (or TD(lambda)) returns ``G_t`` from a target critic; with the
advantage ``A_t = G_t - V(x_t)`` (before the critic's step) the actor
minimises ``-(A_t log pi(u_t | o_t) + entropy_coef H(pi(. | o_t)))``
averaged over the filled steps of every agent.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from troupe_baselines.common.config import OwnRewardsConfig
from troupe_baselines.common.on_policy import OnPolicyAlgorithm, OnPolicyConfig
from troupe_baselines.common.records import Episodes
from troupe_baselines.common.utils import update_target


@dataclasses.dataclass
class IA2CConfig(OnPolicyConfig, OwnRewardsConfig):
    """IA2C's hyperparameters: EPyMARL's (GRU actors of 128 units, lr 5e-4, 10 envs, 5-step returns, entropy 0.001)."""


class IA2C(OnPolicyAlgorithm):
    """IA2C with EPyMARL's defaults: GRU actors of 128 units, lr 5e-4, 10 envs, 5-step returns, entropy 0.001.

    The critic ``V(o_i)`` sees the agent's own observation (and its id when shared).
    """

    name = "ia2c"
    config_class = IA2CConfig
    critic_sees = "observation"

    def train(self, episodes: Episodes) -> float | np.ndarray:
        """One A2C update on the episodes just collected; returns the actor loss."""
        c = self.config
        b = self._tensors(episodes)
        rewards = self._reward(episodes.batch.reward, episodes.batch.filled)
        advantages, critic_loss = self._critic_step(rewards, b)
        log_pi, entropy = self._log_probs(self._logits(b)[:, :-1], b["actions"])
        mask = b["mask"]
        loss = -self._mean((advantages * log_pi + c.entropy_coef * entropy) * mask, mask)
        actor_loss = self._actor_step(loss, entropy, mask)
        self.n_updates += 1
        update_target([(self.critic, self.target_critic)], c.target_update_interval, self.n_updates)
        self.logger.record("train/critic_loss", critic_loss)
        return actor_loss

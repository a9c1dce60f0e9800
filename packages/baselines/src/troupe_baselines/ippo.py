"""Independent PPO (de Witt et al. 2020; the paper's later version): IA2C's networks, the clipped objective.

The PPO update, which MAPPO shares: the log-probabilities ``log pi_old`` of
the collected actions are fixed before the update; then for ``epochs``
passes the critic takes a step (giving the advantages ``A_t``, as in IA2C) and
the actor minimises ``-(min(r_t A_t, clip(r_t, 1 - eps_clip, 1 + eps_clip) A_t)
+ entropy_coef H)`` with the ratio ``r_t = pi(u_t) / pi_old(u_t)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch as th

from troupe_baselines.common.config import hyperparameter
from troupe_baselines.common.records import Episodes
from troupe_baselines.common.utils import update_target
from troupe_baselines.ia2c import IA2C, IA2CConfig


@dataclasses.dataclass
class IPPOConfig(IA2CConfig):
    """IPPO's hyperparameters: EPyMARL's (lr 3e-4, 4 epochs per batch, ratio clip 0.2)."""

    learning_rate: float = 3e-4
    epochs: int = hyperparameter(4, ge=1)  # passes over each collection
    eps_clip: float = hyperparameter(0.2, gt=0, le=1)  # PPO's ratio clip


class IPPO(IA2C):
    """IPPO with EPyMARL's defaults: lr 3e-4, 4 epochs per batch, ratio clip 0.2, critic ``V(o_i)``."""

    name = "ippo"
    config_class = IPPOConfig

    def train(self, episodes: Episodes) -> float | np.ndarray:
        """One PPO update (``epochs`` passes) on the episodes just collected; returns the last actor loss."""
        c = self.config
        b = self._tensors(episodes)
        rewards = self._reward(episodes.batch.reward, episodes.batch.filled)
        mask = b["mask"]
        with th.no_grad():
            old_log_pi = self._log_probs(self._logits(b)[:, :-1], b["actions"])[0]
        for _ in range(c.epochs):
            advantages, critic_loss = self._critic_step(rewards, b)
            log_pi, entropy = self._log_probs(self._logits(b)[:, :-1], b["actions"])
            ratio = th.exp(log_pi - old_log_pi)
            clipped = th.clamp(ratio, 1 - c.eps_clip, 1 + c.eps_clip)
            surrogate = th.minimum(ratio * advantages, clipped * advantages)
            loss = -self._mean((surrogate + c.entropy_coef * entropy) * mask, mask)
            actor_loss = self._actor_step(loss, entropy, mask)
        self.n_updates += 1
        update_target([(self.critic, self.target_critic)], c.target_update_interval, self.n_updates)
        self.logger.record("train/critic_loss", critic_loss)
        return actor_loss

"""Independent A2C (Papoudakis et al. section 2): each agent an actor and a critic on its own observation."""

from __future__ import annotations

import torch as th

from troupe_baselines.common.on_policy import OnPolicyAlgorithm


class IA2C(OnPolicyAlgorithm):
    """IA2C with EPyMARL's defaults: GRU actors of 128 units, lr 5e-4, 10 envs, 5-step returns, entropy 0.001.

    The critic ``V(o_i)`` sees the agent's own observation (and its id when shared).
    """

    name = "ia2c"
    uses_state = False

    def critic_input_dim(self) -> int:
        return self.spaces.obs_dim + (self.n_agents if self.config.share_parameters else 0)

    def critic_inputs(self, obs: th.Tensor, states: th.Tensor) -> th.Tensor:
        return self._with_id(obs)

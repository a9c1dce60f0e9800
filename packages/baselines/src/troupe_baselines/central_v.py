"""Central-V (EPyMARL's MAA2C): decentralised actors, a centralised state-value critic ``V(s)``."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th

from troupe_baselines.common.on_policy import OnPolicyAlgorithm


class CentralV(OnPolicyAlgorithm):
    """Central-V with EPyMARL's defaults: GRU actors of 128 units, lr 5e-4, 10 envs, 5-step returns, entropy 0.01.

    The critic sees the global state (``env.state()``, or the joined observations)
    and, when shared, the agent id, so agents with their own rewards keep their own values.
    """

    name = "central_v"
    defaults: ClassVar[dict[str, Any]] = {"entropy_coef": 0.01}

    def critic_input_dim(self) -> int:
        return self.spaces.state_dim + (self.n_agents if self.config.share_parameters else 0)

    def critic_inputs(self, obs: th.Tensor, states: th.Tensor) -> th.Tensor:
        joint = states.unsqueeze(-2).expand(*states.shape[:-1], self.n_agents, -1)
        return self._with_id(joint)

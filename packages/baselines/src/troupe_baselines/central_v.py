"""Central-V (EPyMARL's MAA2C): decentralised actors, a centralised state-value critic ``V(s)``.

IA2C's update (``ia2c.py``) with a critic that sees the global state
(``env.state()``, or the joined observations) and, when shared, the agent id,
so that agents with their own rewards keep their own values.
"""

from __future__ import annotations

import dataclasses

from troupe_baselines.ia2c import IA2C, IA2CConfig


@dataclasses.dataclass
class CentralVConfig(IA2CConfig):
    """Central-V's hyperparameters: EPyMARL's MAA2C (IA2C's, with entropy 0.01)."""

    entropy_coef: float = 0.01


class CentralV(IA2C):
    """Central-V with EPyMARL's defaults: GRU actors of 128 units, lr 5e-4, 10 envs, 5-step returns, entropy 0.01."""

    name = "central_v"
    config_class = CentralVConfig
    critic_sees = "state"

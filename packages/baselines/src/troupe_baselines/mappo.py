"""MAPPO (Yu et al. 2021; the paper's later version): IPPO's clipped update with Central-V's critic ``V(s)``."""

from __future__ import annotations

import dataclasses

from troupe_baselines.ippo import IPPO, IPPOConfig


@dataclasses.dataclass
class MAPPOConfig(IPPOConfig):
    """MAPPO's hyperparameters: EPyMARL's (lr 3e-4, 4 epochs per batch, ratio clip 0.2, entropy 0.001)."""


class MAPPO(IPPO):
    """MAPPO with EPyMARL's defaults: lr 3e-4, 4 epochs per batch, ratio clip 0.2, entropy 0.001, critic ``V(s)``."""

    name = "mappo"
    config_class = MAPPOConfig
    critic_sees = "state"

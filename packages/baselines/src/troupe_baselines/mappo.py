"""MAPPO (Yu et al. 2021; the paper's later version): Central-V's networks, the clipped objective."""

from __future__ import annotations

from typing import Any, ClassVar

from troupe_baselines.central_v import CentralV


class MAPPO(CentralV):
    """MAPPO with EPyMARL's defaults: lr 3e-4, 4 epochs per batch, ratio clip 0.2, entropy 0.001, critic ``V(s)``."""

    name = "mappo"
    defaults: ClassVar[dict[str, Any]] = {"learning_rate": 3e-4, "epochs": 4, "eps_clip": 0.2, "entropy_coef": 0.001}

"""Independent PPO (de Witt et al. 2020; the paper's later version): IA2C's networks, the clipped objective."""

from __future__ import annotations

from typing import Any, ClassVar

from troupe_baselines.ia2c import IA2C


class IPPO(IA2C):
    """IPPO with EPyMARL's defaults: lr 3e-4, 4 epochs per batch, ratio clip 0.2, critic ``V(o_i)``."""

    name = "ippo"
    defaults: ClassVar[dict[str, Any]] = {"learning_rate": 3e-4, "epochs": 4, "eps_clip": 0.2}

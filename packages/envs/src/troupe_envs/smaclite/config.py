"""Parameters of a SMAC-lite battle (SMAC's names and defaults), validated once at construction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from troupe_envs._utils.params import Params, param


@dataclass(frozen=True)
class SMACliteConfig(Params):
    """Parameters (SMAC's names and defaults).

    ``map_name`` is a shipped map or a path to a map ``.json``; with
    ``unavailable_actions="stop"`` a masked action stops the unit (a dead one
    no-ops) instead of raising.
    """

    label = "smaclite"
    map_name: str = "3m"
    max_cycles: int | None = param(None, ge=1, note="None: the map's time limit")
    reward_only_positive: bool = True
    reward_death_value: float = param(10.0, ge=0)
    reward_win: float = param(200.0, ge=0)
    reward_defeat: float = 0.0
    reward_negative_scale: float = param(0.5, ge=0)
    reward_scale: bool = True
    reward_scale_rate: float = param(20.0, gt=0)
    state_last_action: bool = True
    unavailable_actions: Literal["raise", "stop"] = "raise"

"""Parameters of a repeated matrix game, validated once at construction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from troupe_envs._utils.params import Params, param


@dataclass(frozen=True)
class MatrixConfig(Params):
    """A two-player, three-action cooperative game repeated ``max_cycles`` times.

    ``game="climbing"`` is Claus & Boutilier's climbing game; ``game="penalty"``
    the penalty game, whose miscoordinated corners pay ``-penalty`` (the
    paper's k = -penalty).  Both agents receive the payoff of the joint action.
    """

    label = "matrix"
    game: Literal["climbing", "penalty"] = "climbing"
    penalty: float = param(0.0, ge=0, note="k = -penalty in the penalty game")
    max_cycles: int = param(25, ge=1)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.game == "climbing" and self.penalty:
            raise ValueError(f"matrix: penalty applies to the penalty game, not the climbing game (got {self.penalty})")

    @property
    def payoff(self) -> np.ndarray:
        """``[3, 3]``: the common payoff of agent_0's action (row) and agent_1's (column)."""
        if self.game == "climbing":
            return np.array([[11, -30, 0], [-30, 7, 0], [0, 6, 5]], np.float64)
        k = -self.penalty
        return np.array([[k, 0, 10], [0, 2, 0], [10, 0, k]], np.float64)

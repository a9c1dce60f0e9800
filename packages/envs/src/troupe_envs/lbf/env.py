"""Level-Based Foraging as a PettingZoo ``ParallelEnv``, and as a vector env of many copies.

| | |
|---|---|
| Import | `from troupe_envs import lbf_v0` or `troupe_envs.make("lbf/8x8-2p-3f-v0")` |
| Vector env | `troupe_envs.make_vec("lbf/8x8-2p-3f-v0", num_envs=256)` |
| Agents | `agent_0` ... `agent_{players-1}` |
| Actions | `Discrete(6)`: 0 NONE, 1 NORTH, 2 SOUTH, 3 WEST, 4 EAST, 5 LOAD |
| Observations | `Box` of `3*max_num_food + 3*players` floats (or `(3, 2*sight+1, 2*sight+1)` grids) |
| State | `Box` of `3*max_num_food + 3*players` floats (absolute positions and levels) |
| Action mask | `infos[agent]["action_mask"]`, int8 |

Agents with levels walk a grid and pick up food whose level is at most the
sum of the levels of the agents loading it together.  An episode terminates
when all food is collected and is truncated at ``max_cycles`` steps.  See the
package README for the rules, every parameter and the differences to the
original ``lbforaging`` package.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from troupe_envs._utils.batched import BatchedParallelEnv
from troupe_envs._utils.vector import TroupeVectorEnv
from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.game import ForagingGame, GameCopy

METADATA = {"name": "lbf_v0", "render_modes": ["human", "rgb_array", "ansi"], "render_fps": 5}


class LBFEnv(BatchedParallelEnv):
    """Level-Based Foraging; build it with :func:`troupe_envs.lbf_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {**METADATA, "is_parallelizable": True}

    def __init__(self, config: LBFConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        super().__init__(ForagingGame(config), render_mode, task_id)
        self.config = config

    @property
    def game(self) -> GameCopy:
        """The game's state (positions, levels, field) as Python values, and ``set_state``, for tests and tools."""
        return self._game.view(0)

    def _observe(self, game: GameCopy) -> np.ndarray:
        """Every agent's observation of ``game`` (this env's :attr:`game`), stacked."""
        return game.observations()

    def __repr__(self) -> str:
        return self._describe(self._changed(self.config))


class LBFVectorEnv(TroupeVectorEnv):
    """``num_envs`` copies of an LBF task; build it with :func:`troupe_envs.make_vec`."""

    metadata: ClassVar[dict[str, Any]] = METADATA

    def __init__(
        self,
        config: LBFConfig,
        num_envs: int,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
    ) -> None:
        game = ForagingGame(config, num_envs)
        super().__init__(game, render_mode=render_mode, task_id=task_id, seed=seed, config=config)

"""SMAC-lite: StarCraft II micromanagement battles in numpy, as a PettingZoo ``ParallelEnv`` and as a vector env.

| | |
|---|---|
| Import | `from troupe_envs import smaclite_v0` or `troupe_envs.make("smaclite/3m-v0")` |
| Vector env | `troupe_envs.make_vec("smaclite/3m-v0", num_envs=256)` |
| Agents | `agent_0` ... one per allied unit, in the map's order; dead agents stay until the end |
| Actions | `Discrete(6 + n_enemies)`: 0 no-op (dead only), 1 stop, 2-5 move N/S/E/W, 6+j attack enemy j |
| Observations | `Box(-1, 1)`, SMAC's layout (see :mod:`troupe_envs.smaclite.observations`) |
| State | `Box(-1, 1)`, SMAC's layout, last actions included by default |
| Action mask | `infos[agent]["action_mask"]`, int8; a masked action raises `ValueError` (or stops) |
| Reward | SMAC's team reward, the same for every agent (damage, +10 a kill, +200 a win; max return 20; `rewards.py`) |

A medivac's actions 6+j heal ally j instead.

An episode terminates when one side has no units left (``infos[agent]["battle_won"]``
says who won) and is truncated at the map's time limit (SMAC's per map).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from troupe_envs._utils.batched import BatchedParallelEnv
from troupe_envs._utils.vector import TroupeVectorEnv
from troupe_envs.smaclite.config import SMACliteConfig
from troupe_envs.smaclite.game import BattleCopy, SMACliteGame
from troupe_envs.smaclite.maps import MapSpec

METADATA = {"name": "smaclite_v0", "render_modes": ["human", "rgb_array"], "render_fps": 8}


class SMACliteEnv(BatchedParallelEnv):
    """A SMAC-like battle; build it with :func:`troupe_envs.smaclite_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {**METADATA, "is_parallelizable": True}

    def __init__(self, config: SMACliteConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        game = SMACliteGame(config)
        super().__init__(game, render_mode, task_id)
        self.config = config
        self.map: MapSpec = game.map
        self.n_actions = game.n_actions

    @property
    def battle(self) -> BattleCopy:
        """The battle's units (arrays that can be written) and rules, for tests and tools."""
        return self._game.view(0)

    @property
    def last_actions(self) -> np.ndarray:
        """Each agent's action of the last step (-1 before the first), as ``state()`` shows it (writable)."""
        return self._game.last_actions[0]

    def __repr__(self) -> str:
        return self._describe(self._changed(self.config))


class SMACliteVectorEnv(TroupeVectorEnv):
    """``num_envs`` copies of a SMAC-lite task; build it with :func:`troupe_envs.make_vec`.

    Besides the action masks, ``infos["battle_won"]`` (``[num_envs]`` bool) says in which copies
    the allies won the step's battle (``infos["final_battle_won"]`` for the episodes that ended).
    """

    metadata: ClassVar[dict[str, Any]] = METADATA

    def __init__(
        self,
        config: SMACliteConfig,
        num_envs: int,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
    ) -> None:
        game = SMACliteGame(config, num_envs)
        super().__init__(game, render_mode=render_mode, task_id=task_id, seed=seed, config=config)

"""The multi-robot warehouse as a PettingZoo ``ParallelEnv``, and as a vector env of many copies.

| | |
|---|---|
| Import | `troupe_envs.make("rware/tiny-2ag-v0")` or `from troupe_envs import rware_v0` |
| Vector env | `troupe_envs.make_vec("rware/tiny-2ag-v0", num_envs=256)` |
| Agents | `agent_0` ... `agent_{n_agents-1}` |
| Actions | `Discrete(5)`: 0 NOOP, 1 FORWARD, 2 LEFT, 3 RIGHT, 4 TOGGLE_LOAD (`MultiDiscrete` with message bits) |
| Observations | flattened `Box` (71 for sensor range 1), or dict, image, image+features |
| State | `Box`: every robot's position, heading and load, every shelf's position and request flag |
| Episode | truncated after `max_cycles` (500) steps, or `max_inactivity_steps` without a delivery |

Robots fetch requested shelves, carry them to a goal cell (the delivery pays
when a requested shelf reaches a goal) and bring them back to a free shelf
cell.  See the package README for the rules and the differences to ``rware``.
"""

from __future__ import annotations

from typing import Any, ClassVar

from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs._utils.batched import BatchedParallelEnv
from troupe_envs._utils.vector import TroupeVectorEnv
from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.game import WarehouseGame
from troupe_envs.rware.layout import Layout
from troupe_envs.rware.view import GameCopy

METADATA = {"name": "rware_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10}


class RWAREEnv(BatchedParallelEnv):
    """The multi-robot warehouse; build it with :func:`troupe_envs.rware_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {**METADATA, "is_parallelizable": True}

    def __init__(self, config: RWAREConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        super().__init__(WarehouseGame(config), render_mode, task_id)
        self.config = config
        self.layout: Layout = self._game.layout

    @property
    def game(self) -> GameCopy:
        """The game's state (cells, headings, shelves, requests) as Python values, and ``set_state``, for tests
        and tools."""
        return self._game.view(0)

    def _observe(self, game: GameCopy) -> list[Any]:
        """Every agent's observation of ``game`` (this env's :attr:`game`)."""
        return game.observations()

    def __repr__(self) -> str:
        return self._describe(_changed(self.config, self.layout))


class RWAREVectorEnv(TroupeVectorEnv):
    """``num_envs`` copies of a warehouse task; build it with :func:`troupe_envs.make_vec`."""

    metadata: ClassVar[dict[str, Any]] = METADATA

    def __init__(
        self,
        config: RWAREConfig,
        num_envs: int,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
    ) -> None:
        game = WarehouseGame(config, num_envs)
        super().__init__(game, render_mode=render_mode, task_id=task_id, seed=seed, config=config)
        self.layout: Layout = game.layout

    def _changed_params(self) -> dict[str, Any]:
        return _changed(self.config, self.layout)


def _changed(config: RWAREConfig, layout: Layout) -> dict[str, Any]:
    """The parameters that differ from the defaults, a custom layout by its size."""
    params = TroupeParallelEnv._changed(config)
    if "layout" in params:
        params["layout"] = f"{layout.rows}x{layout.cols}"
    return params

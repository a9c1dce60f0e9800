"""The multi-robot warehouse as a PettingZoo ``ParallelEnv``.

| | |
|---|---|
| Import | `troupe_envs.make("rware/tiny-2ag-v0")` or `from troupe_envs import rware_v0` |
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

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs.rware import observations
from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.game import WarehouseGame
from troupe_envs.rware.layout import Layout
from troupe_envs.rware.rendering import render_rgb


class RWAREEnv(TroupeParallelEnv):
    """The multi-robot warehouse; build it with :func:`troupe_envs.rware_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "rware_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(self, config: RWAREConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        super().__init__(render_mode, task_id)
        self.config = config
        if config.layout is not None:
            self.layout = Layout.parse(config.layout)
        else:
            self.layout = Layout.generate(config.shelf_columns, config.shelf_rows, config.column_height)
        self._game = WarehouseGame(config, self.layout)
        self._observe = observations.ObservationBuilder(config, self.layout.rows, self.layout.cols)
        self.possible_agents = [f"agent_{i}" for i in range(config.n_agents)]
        self.max_cycles = config.max_cycles
        rows, cols = self.layout.rows, self.layout.cols
        self.observation_spaces = {a: observations.observation_space(config, rows, cols) for a in self.possible_agents}
        if config.msg_bits:
            self.action_spaces = {a: spaces.MultiDiscrete([5] + [2] * config.msg_bits) for a in self.possible_agents}
        else:
            self.action_spaces = {a: spaces.Discrete(5) for a in self.possible_agents}
        self._actions = ActionChecker(self.action_spaces)
        self.state_space = observations.state_space(config.n_agents, self._game.n_shelves)
        self._mask = np.ones(5, np.int8)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        self._game.reset(self._seed(seed))
        self.agents = self.possible_agents[:]
        obs = dict(zip(self.possible_agents, self._observe(self._game)))
        if self.render_mode == "human":
            self.render()
        return obs, self._infos()

    def step(self, actions: dict[str, Any]):
        chosen = self._checked_actions(actions)
        game, config = self._game, self.config
        if config.msg_bits:  # MultiDiscrete([5, 2, ...]): a move and the message bits
            moves, messages = [int(a[0]) for a in chosen], [a[1:].tolist() for a in chosen]
        else:
            moves, messages = chosen, None
        rewards = game.step(moves, self.np_random, messages)
        agents = self.possible_agents
        truncated = game.current_step >= self.max_cycles or (
            config.max_inactivity_steps is not None and game.inactive_steps >= config.max_inactivity_steps
        )
        if truncated:
            self.agents = []
        obs = dict(zip(agents, self._observe(game)))
        if self.render_mode == "human":
            self.render()
        return (
            obs,
            dict(zip(agents, rewards)),
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, truncated),
            self._infos(),
        )

    def state(self) -> np.ndarray:
        self._require_started("state()")
        return observations.global_state(self._game)

    def _render_frame(self) -> np.ndarray:
        return render_rgb(self._game)

    # ---------------------------------------------------------------- helpers
    def _infos(self) -> dict[str, dict[str, Any]]:
        if self.config.msg_bits:
            bits = self.config.msg_bits
            return {
                a: {"action_mask": (self._mask.copy(), *(np.ones(2, np.int8) for _ in range(bits)))}
                for a in self.possible_agents
            }
        return {a: {"action_mask": self._mask.copy()} for a in self.possible_agents}

    @property
    def game(self) -> WarehouseGame:
        """The underlying game state, for tests and tools."""
        return self._game

    def __repr__(self) -> str:
        params = self._changed(self.config)
        if "layout" in params:
            params["layout"] = f"{self.layout.rows}x{self.layout.cols}"
        return self._describe(params)

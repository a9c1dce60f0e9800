"""Level-Based Foraging as a PettingZoo ``ParallelEnv``.

| | |
|---|---|
| Import | `from troupe_envs import lbf_v0` or `troupe_envs.make("lbf/8x8-2p-3f-v0")` |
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
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs.lbf import observations
from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.game import ForagingGame
from troupe_envs.lbf.rendering import render_ansi, render_rgb


class LBFEnv(TroupeParallelEnv):
    """Level-Based Foraging; build it with :func:`troupe_envs.lbf_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "lbf_v0",
        "render_modes": ["human", "rgb_array", "ansi"],
        "render_fps": 5,
        "is_parallelizable": True,
    }

    def __init__(self, config: LBFConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        super().__init__(render_mode, task_id)
        self.config = config
        self.possible_agents = [f"agent_{i}" for i in range(config.players)]
        self.observation_spaces = {a: observations.observation_space(config) for a in self.possible_agents}
        self.action_spaces = {a: spaces.Discrete(6) for a in self.possible_agents}
        self._actions = ActionChecker(self.action_spaces)
        self.state_space = observations.state_space(config)
        self.max_cycles = config.max_cycles
        self._game = ForagingGame(config)
        self._observe = observations.ObservationBuilder(config)

    # ------------------------------------------------------------- PettingZoo
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        self._game.reset(self._seed(seed))
        self.agents = self.possible_agents[:]
        obs = dict(zip(self.possible_agents, self._observe(self._game), strict=True))
        if self.render_mode == "human":
            self.render()
        return obs, self._infos()

    def step(self, actions: dict[str, Any]):
        chosen = self._checked_actions(actions)
        game = self._game
        rewards = game.step(chosen)
        agents = self.possible_agents
        terminated = not game.food_cells
        truncated = not terminated and game.current_step >= self.max_cycles
        if terminated or truncated:
            self.agents = []
        obs = dict(zip(agents, self._observe(game)))
        if self.render_mode == "human":
            self.render()
        infos = self._infos()
        return (
            obs,
            dict(zip(agents, rewards)),
            dict.fromkeys(agents, terminated),
            dict.fromkeys(agents, truncated),
            infos,
        )

    def state(self) -> np.ndarray:
        self._require_started("state()")
        return observations.global_state(self._game)

    def _render_text(self) -> str:
        return render_ansi(self._game, self.max_cycles)

    def _render_frame(self) -> np.ndarray:
        return render_rgb(self._game, self._observe.sight, self._observe.full_view)

    # ---------------------------------------------------------------- helpers
    def _infos(self) -> dict[str, dict[str, np.ndarray]]:
        masks = observations.MASKS
        return {a: {"action_mask": masks[bits].copy()} for a, bits in zip(self.possible_agents, self._game.valid)}

    @property
    def game(self) -> ForagingGame:
        """The underlying game state (positions, levels, field), for tests and tools."""
        return self._game

    def __repr__(self) -> str:
        return self._describe(self._changed(self.config))

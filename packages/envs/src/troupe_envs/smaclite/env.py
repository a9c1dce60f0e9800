"""SMAC-lite: StarCraft II micromanagement battles in pure Python, as a PettingZoo ``ParallelEnv``.

| | |
|---|---|
| Import | `from troupe_envs import smaclite_v0` or `troupe_envs.make("smaclite/3m-v0")` |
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
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs.smaclite.battle import Battle
from troupe_envs.smaclite.config import SMACliteConfig
from troupe_envs.smaclite.maps import MapSpec, load_map
from troupe_envs.smaclite.observations import ObservationBuilder
from troupe_envs.smaclite.rendering import render_rgb
from troupe_envs.smaclite.rewards import TeamReward

ACTION_NAMES = ("no-op", "stop", "north", "south", "east", "west")


class SMACliteEnv(TroupeParallelEnv):
    """A SMAC-like battle; build it with :func:`troupe_envs.smaclite_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "smaclite_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 8,
        "is_parallelizable": True,
    }

    def __init__(self, config: SMACliteConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        super().__init__(render_mode, task_id)
        self.config = config
        self.map: MapSpec = load_map(config.map_name)
        self.battle = Battle(self.map)
        self._builder = ObservationBuilder(self.battle, config.state_last_action)
        b, ob = self.battle, self._builder
        self.n_actions = ob.n_actions
        self.possible_agents = [f"agent_{i}" for i in range(b.n_agents)]
        self.observation_spaces = {a: spaces.Box(-1.0, 1.0, (ob.obs_dim,), np.float32) for a in self.possible_agents}
        self.action_spaces = {a: spaces.Discrete(ob.n_actions) for a in self.possible_agents}
        self._actions = ActionChecker(self.action_spaces)
        self.state_space = spaces.Box(-1.0, 1.0, (ob.state_dim,), np.float32)
        self.max_cycles = config.max_cycles if config.max_cycles is not None else self.map.time_limit
        self._reward = TeamReward(b, config)
        self.steps = 0
        self.last_actions = np.full(b.n_agents, -1)
        self.battle_won = False
        self._masks = ob.action_masks()

    # ------------------------------------------------------------- PettingZoo
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        self._seed(seed)  # the start is the map's; the generator orders the volleys of each tick
        self.battle.reset()
        self.steps = 0
        self.last_actions[:] = -1
        self.battle_won = False
        self.agents = self.possible_agents[:]
        self._masks = self._builder.action_masks()
        if self.render_mode == "human":
            self.render()
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]):
        chosen = self._checked_actions(actions)
        for i, action in enumerate(chosen):
            if not self._masks[i, action]:
                if self.config.unavailable_actions == "raise":
                    raise ValueError(self._explain_masked(i, action))
                chosen[i] = 1 if self.battle.alive[i] else 0
        outcome = self._reward.play(chosen, self.np_random)
        self.last_actions[:] = chosen
        self.steps += 1
        self.battle_won = outcome.won
        terminated = outcome.over
        truncated = not terminated and self.steps >= self.max_cycles
        agents = self.possible_agents
        if terminated or truncated:
            self.agents = []
        self._masks = self._builder.action_masks()
        obs = self._observations()
        if self.render_mode == "human":
            self.render()
        return (
            obs,
            dict.fromkeys(agents, outcome.reward),
            dict.fromkeys(agents, terminated),
            dict.fromkeys(agents, truncated),
            self._infos(),
        )

    def state(self) -> np.ndarray:
        self._require_started("state()")
        return self._builder.state(self.last_actions)

    def _render_frame(self) -> np.ndarray:
        return render_rgb(self.battle)

    # ---------------------------------------------------------------- helpers
    def _observations(self) -> dict[str, np.ndarray]:
        return dict(zip(self.possible_agents, self._builder.observe(self._masks)))

    def _infos(self) -> dict[str, dict[str, Any]]:
        won = self.battle_won
        return {
            a: {"action_mask": self._masks[i].copy(), "battle_won": won} for i, a in enumerate(self.possible_agents)
        }

    def _explain_masked(self, i: int, action: int) -> str:
        agent = self.possible_agents[i]
        b = self.battle
        if not b.alive[i]:
            why = "the agent is dead and may only take 0 (no-op)"
        elif action == 0:
            why = "no-op is only for dead agents; use 1 (stop) to stand still"
        elif action < 6:
            why = f"the ground to the {ACTION_NAMES[action]} is blocked"
        elif b.healer[i]:
            why = f"ally {action - 6} is dead, a medivac or out of healing reach"
        else:
            why = f"enemy {action - 6} is dead or out of range (6)"
        return f"action {action} of {agent!r} is not available: {why}; see infos[agent]['action_mask']"

    def __repr__(self) -> str:
        return self._describe(self._changed(self.config))

"""SMAC-lite: StarCraft II micromanagement battles in pure Python, as a PettingZoo ``ParallelEnv``.

| | |
|---|---|
| Import | `from troupe_envs import smaclite_v0` or `troupe_envs.make("smaclite/3m-v0")` |
| Agents | `agent_0` ... one per allied unit, in the map's order; dead agents stay until the end |
| Actions | `Discrete(6 + n_enemies)`: 0 no-op (dead only), 1 stop, 2-5 move N/S/E/W, 6+j attack enemy j |
| Observations | `Box(-1, 1)`, SMAC's layout (see :mod:`troupe_envs.smaclite.observations`) |
| State | `Box(-1, 1)`, SMAC's layout, last actions included by default |
| Action mask | `infos[agent]["action_mask"]`, int8; a masked action raises `ValueError` (or stops) |
| Reward | SMAC's team reward (damage, +10 a kill, +200 a win; max return 20), the same for every agent |

A medivac's actions 6+j heal ally j instead.

An episode terminates when one side has no units left (``infos[agent]["battle_won"]``
says who won) and is truncated at the map's time limit (SMAC's per map).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs._utils.params import Params, param
from troupe_envs.smaclite.battle import Battle
from troupe_envs.smaclite.maps import MapSpec, load_map
from troupe_envs.smaclite.observations import ObservationBuilder
from troupe_envs.smaclite.rendering import render_rgb

ACTION_NAMES = ("no-op", "stop", "north", "south", "east", "west")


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
        enemies = slice(b.n_agents, None)
        self.max_reward = (
            b.n_enemies * config.reward_death_value
            + config.reward_win
            + float((b.hp_max[enemies] + b.shield_max[enemies]).sum())
        )
        self.steps = 0
        self.last_actions = np.full(b.n_agents, -1)
        self.battle_won = False
        self._masks = ob.action_masks()

    # ------------------------------------------------------------- PettingZoo
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        self.battle.reset(self._seed(seed))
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
        b, c = self.battle, self.config
        nA = b.n_agents
        before_hp = b.hp + b.shield
        before_alive = b.alive.copy()
        for i, action in enumerate(chosen):
            b.order(i, action)
        b.run_step()
        self.last_actions[:] = chosen
        self.steps += 1

        lost = before_hp - (b.hp + b.shield)
        killed = before_alive & ~b.alive
        delta_enemy = lost[nA:].sum() + c.reward_death_value * killed[nA:].sum()
        allies_left, enemies_left = b.team_alive(0), b.team_alive(1)
        only_medivacs = allies_left > 0 and bool(b.healer[:nA][b.alive[:nA]].all())
        won = enemies_left == 0 and allies_left > 0
        lost_battle = (allies_left == 0 or only_medivacs) and enemies_left > 0
        terminated = won or lost_battle or (allies_left == 0 and enemies_left == 0)
        if c.reward_only_positive:
            reward = abs(delta_enemy)
        else:
            delta_ally = lost[:nA].sum() + c.reward_death_value * killed[:nA].sum()
            reward = delta_enemy - c.reward_negative_scale * delta_ally
        if won:
            reward += c.reward_win
        elif lost_battle and not c.reward_only_positive:
            reward += c.reward_defeat
        if c.reward_scale:
            reward = reward / (self.max_reward / c.reward_scale_rate)
        self.battle_won = won
        truncated = not terminated and self.steps >= self.max_cycles
        agents = self.possible_agents
        if terminated or truncated:
            self.agents = []
        self._masks = self._builder.action_masks()
        obs = self._observations()
        if self.render_mode == "human":
            self.render()
        reward = float(reward)
        return (
            obs,
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, bool(terminated)),
            dict.fromkeys(agents, bool(truncated)),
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

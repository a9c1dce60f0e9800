"""SMAC-lite's rules over a batch of copies: orders, the battle's ticks, SMAC's reward and masks, who won.

The single env is the batch of one copy (:class:`~troupe_envs.smaclite.env.SMACliteEnv`), the
vector env the same rules with many (:class:`~troupe_envs.smaclite.env.SMACliteVectorEnv`).  A
battle starts from its map's layout and draws one key per episode from the copy's generator; the
key orders the volleys of every tick (:mod:`~troupe_envs.smaclite.combat`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.batched import ALL, BatchedGame, Envs
from troupe_envs.smaclite import combat
from troupe_envs.smaclite.battle import Battle
from troupe_envs.smaclite.config import SMACliteConfig
from troupe_envs.smaclite.maps import load_map
from troupe_envs.smaclite.observations import Observer
from troupe_envs.smaclite.rewards import TeamReward

ACTION_NAMES = ("no-op", "stop", "north", "south", "east", "west")


class SMACliteGame(BatchedGame):
    """``num_envs`` battles on one map: ``reset(envs, rngs)`` sets the map's start, ``step(actions)`` plays."""

    def __init__(self, config: SMACliteConfig, num_envs: int = 1) -> None:
        super().__init__(num_envs)
        self.config = config
        self.map = load_map(config.map_name)
        self.battle = Battle(self.map, num_envs)
        self.observer = ob = Observer(self.battle, config.state_last_action)
        self.n_agents, self.n_actions = self.battle.n_agents, ob.n_actions
        self.agents = tuple(f"agent_{i}" for i in range(self.n_agents))
        self.observation_space = spaces.Box(-1.0, 1.0, (ob.obs_dim,), np.float32)
        self.action_space = spaces.Discrete(ob.n_actions)
        self.state_space = spaces.Box(-1.0, 1.0, (ob.state_dim,), np.float32)
        self.max_cycles = config.max_cycles if config.max_cycles is not None else self.map.time_limit
        self._reward = TeamReward(self.battle, config)
        self._stop = config.unavailable_actions == "stop"
        self._agent_rows = np.arange(self.n_agents)
        #: each agent's action of the last step (-1 before the first), as the state's one-hot shows it
        self.last_actions = np.full((num_envs, self.n_agents), -1)
        self.battle_won = np.zeros(num_envs, bool)

    # ------------------------------------------------------------ the rules
    def reset(self, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        if not len(envs):
            return
        self.battle.keys[envs] = [rng.integers(2**64, dtype=np.uint64) for rng in rngs]
        self.battle.reset(envs)
        self.steps[envs] = 0
        self.last_actions[envs] = -1
        self.battle_won[envs] = False
        self.observer.look(envs)

    def refused(self, actions: np.ndarray) -> tuple[int, int, str] | None:
        if self._stop:
            return None
        playable = np.take_along_axis(self.observer.masks, actions[..., None], axis=2)
        if playable.all():
            return None
        env, agent = (int(i) for i in np.argwhere(playable[..., 0] == 0)[0])
        return env, agent, self._why(env, agent, int(actions[env, agent]))

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Play checked actions ``[num_envs, n_agents]``; with ``unavailable_actions="stop"`` a masked one stops
        the unit (a dead one no-ops)."""
        b = self.battle
        if self._stop:
            playable = np.take_along_axis(self.observer.masks, actions[..., None], axis=2)[..., 0]
            actions = np.where(playable, actions, b.alive[:, : self.n_agents].astype(np.int64))
        health_before = b.hp + b.shield
        alive_before = b.alive.copy()
        b.order(actions)
        b.run_step(self.steps)
        reward, won, over = self._reward(health_before, alive_before)
        self.last_actions[:] = actions
        self.battle_won = won
        self.observer.look()
        rewards = np.repeat(reward[:, None], self.n_agents, axis=1)
        return rewards, over, self.time_limit(over)

    def _why(self, env: int, agent: int, action: int) -> str:
        b = self.battle
        if not b.alive[env, agent]:
            return "the agent is dead and may only take 0 (no-op)"
        if action == 0:
            return "no-op is only for dead agents; use 1 (stop) to stand still"
        if action < 6:
            return f"the ground to the {ACTION_NAMES[action]} is blocked"
        if b.healer[agent]:
            return f"ally {action - 6} is dead, a medivac or out of healing reach"
        return f"enemy {action - 6} is dead or out of range (6)"

    # ------------------------------------------------------------ what is seen
    def observations(self, envs: Envs = ALL) -> np.ndarray:
        return self.observer.observe(envs)

    def action_masks(self, envs: Envs = ALL) -> np.ndarray:
        masks = self.observer.masks[envs]
        return masks.copy() if envs is ALL else masks

    def states(self, envs: Envs = ALL) -> np.ndarray:
        return self.observer.state(self.last_actions[envs], envs)

    def infos(self, envs: Envs = ALL) -> dict[str, np.ndarray]:
        won = self.battle_won[envs]
        return {"battle_won": won.copy() if envs is ALL else won}

    def render_rgb(self, index: int) -> np.ndarray:
        from troupe_envs.smaclite.rendering import render_rgb

        return render_rgb(self.view(index))

    def view(self, index: int) -> BattleCopy:
        """Copy ``index`` of the batch: its units' arrays (views that can be written) and its rules."""
        return BattleCopy(self, index)


class BattleCopy:
    """One copy of a :class:`SMACliteGame`'s battle, for tests, tools and rendering.

    Its state (``pos``, ``hp``, ``shield``, ``energy``, ``cooldown``, ``alive``,
    ``command``, ``target``, ``point``, ``last_hit``) is views of the copy's rows
    (writing them changes the game); the unit statistics (``speed``,
    ``radius``, ``mobile``, ``ground``, ...) are the battle's, shared by all copies.
    """

    _ROWS = ("hp", "shield", "energy", "cooldown", "alive", "command", "target", "last_hit")

    def __init__(self, game: SMACliteGame, index: int) -> None:
        self.game, self.index = game, index
        self.spec = game.map

    def __getattr__(self, name: str) -> Any:
        battle = self.__dict__["game"].battle
        if name in BattleCopy._ROWS:
            return getattr(battle, name)[self.__dict__["index"]]
        return getattr(battle, name)

    @property
    def pos(self) -> np.ndarray:
        """``[unit, (x, y)]``."""
        return self.game.battle.xy[self.index].T

    @property
    def point(self) -> np.ndarray:
        """``[unit, (x, y)]``: where each unit's MOVE or ATTACK_MOVE goes."""
        return self.game.battle.point[self.index].T

    @property
    def time(self) -> float:
        """The battle's clock (s), as ``last_hit`` reads it."""
        return self.game.battle.clock

    def _one(self) -> np.ndarray:
        return np.array([self.index])

    def _damage(self, attacker: int, unit: int) -> None:
        """Unit ``attacker`` fires one volley at ``unit`` (no splash)."""
        victims = np.zeros((1, self.game.battle.n_units), bool)
        victims[0, unit] = True
        combat.damage(self.game.battle, self._one(), np.array([attacker]), victims)

    def _fire(self, shooters: Sequence[int]) -> None:
        """The ``shooters`` fire at their targets (splash included), in this tick's order."""
        b = self.game.battle
        ready = np.zeros((b.num_envs, b.n_units), bool)
        ready[self.index, list(shooters)] = True
        combat.fire(b, ready, self.game.steps * 8)

    def _measure(self) -> None:
        """Measure the battle's pairwise distances again (after writing ``pos``)."""
        self.game.battle.measure(self._one())

    def _open(self, points: np.ndarray) -> np.ndarray:
        """Whether ``points`` ``[..., 2]`` are on open ground."""
        b = self.game.battle
        x, y = points[..., 0], points[..., 1]
        h, w = b.pathable.shape
        inside = (x >= 0) & (y >= 0) & (x < b.size[0]) & (y < b.size[1])
        return inside & b.pathable[np.clip(y.astype(int), 0, h - 1), np.clip(x.astype(int), 0, w - 1)]

    def action_masks(self) -> np.ndarray:
        """The masks of this copy's agents at the units' current positions (and stores them as the step's)."""
        self.game.observer.look(self._one())
        return self.game.observer.masks[self.index].copy()

    def observe(self) -> np.ndarray:
        """``[agents, obs_dim]``: this copy's observations from the last :meth:`action_masks` or step."""
        return self.game.observer.observe(self._one())[0]

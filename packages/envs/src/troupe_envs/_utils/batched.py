"""A family's rules over a batch of copies, and the PettingZoo env that plays one copy of them.

A family vectorised this way writes its game once, as a :class:`BatchedGame`
whose state arrays carry a leading axis over ``num_envs`` copies.  Its
single env is a :class:`BatchedParallelEnv`, the game with one copy behind
PettingZoo's dicts, and its vector env (:class:`~troupe_envs._utils.vector.TroupeVectorEnv`)
the same game with many copies behind arrays: both run the same rule code,
so the golden-trajectory tests of the single env cover the vector env too.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.base import TroupeParallelEnv

#: an index of copies: ``slice(None)`` (all of them, as views) or an int array
Envs = slice | np.ndarray

ALL: slice = slice(None)


class BatchedGame:
    """The rules of one family over ``num_envs`` copies; subclasses implement the game.

    Spaces describe one agent of one copy (``action_space``,
    ``observation_space``) or one copy (``state_space``), and every agent has
    the same ones, unless ``agent_observation_spaces``/``agent_action_spaces``
    give each agent its own: the game then pads every agent's observations,
    masks and continuous actions to the first two (MPE).  Methods that read
    the state take ``envs``, the copies to read (:data:`ALL` or an int
    array), and return fresh arrays with those copies on the leading axis.
    """

    agents: tuple[str, ...]
    observation_space: spaces.Space
    action_space: spaces.Discrete | spaces.Box
    state_space: spaces.Box
    max_cycles: int
    #: each agent's own spaces, where agents differ (None: all have ``observation_space``, ``action_space``)
    agent_observation_spaces: dict[str, spaces.Space] | None = None
    agent_action_spaces: dict[str, spaces.Space] | None = None
    #: each copy's generator, for games that draw while stepping (RWARE's new requests): the env sets it before
    #: every step (the single env to ``(np_random,)``, the vector env to its ``np_randoms``)
    rngs: Sequence[np.random.Generator] = ()

    def __init__(self, num_envs: int) -> None:
        self.num_envs = num_envs
        #: steps played in each copy's current episode
        self.steps = np.zeros(num_envs, np.int64)

    def reset(self, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Start a new episode in copies ``envs``, copy ``envs[k]`` drawing from ``rngs[k]``."""
        raise NotImplementedError

    def refused(self, actions: np.ndarray) -> tuple[int, int, str] | None:
        """The first ``(copy, agent index, why)`` whose checked action the rules refuse to play now, or None (the
        default: every action in the space is played; SMAC-lite refuses masked ones).  The envs raise it as a
        ``ValueError`` naming the agent (and the copy), before anything changes."""
        return None

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One step of every copy: checked actions ``[num_envs, n_agents]`` -> rewards
        ``[num_envs, n_agents]`` (float64), and which copies terminated and which were truncated
        (``[num_envs]`` bools; a copy that terminates at its time limit is only terminated)."""
        raise NotImplementedError

    def observations(self, envs: Envs = ALL) -> np.ndarray:
        """``[len(envs), n_agents, *observation_space.shape]`` (a dict of such arrays where the observations are
        dicts, as :attr:`array_observation_space` describes)."""
        raise NotImplementedError

    @property
    def array_observation_space(self) -> spaces.Space:
        """One agent's observation as :meth:`observations` holds it: a ``Box``, or a ``Dict`` of them."""
        return self.observation_space

    def agent_observations(self) -> Sequence[Any]:
        """Each agent's observation of copy 0 as the single env hands it out (in ``observation_space``)."""
        return self.observations()[0]

    def action_masks(self, envs: Envs = ALL) -> np.ndarray | None:
        """``[len(envs), n_agents, n_actions]`` int8, 1 where the rules allow the action now (None where the actions
        are continuous)."""
        raise NotImplementedError

    def agent_action_masks(self) -> Sequence[np.ndarray] | None:
        """Each agent's action mask of copy 0 as the single env hands it out (None: the single env has none)."""
        return self.action_masks()[0]

    def one_copy_actions(self, chosen: list[Any]) -> np.ndarray:
        """The single env's checked actions (one per agent) as :meth:`step` takes those of one copy."""
        return np.array((chosen,), np.int64)

    def states(self, envs: Envs = ALL) -> np.ndarray:
        """``[len(envs), *state_space.shape]``."""
        raise NotImplementedError

    def infos(self, envs: Envs = ALL) -> dict[str, np.ndarray]:
        """Per-copy values a family reports besides the masks (e.g. who won), each ``[len(envs), ...]``."""
        return {}

    def render_rgb(self, index: int) -> np.ndarray:
        raise NotImplementedError

    def render_ansi(self, index: int) -> str:
        raise NotImplementedError

    def time_limit(self, terminated: np.ndarray) -> np.ndarray:
        """Count a step in every copy; the copies that reach ``max_cycles`` without terminating are truncated."""
        np.add(self.steps, 1, out=self.steps)
        return (self.steps >= self.max_cycles) > terminated  # and not terminated


class BatchedParallelEnv(TroupeParallelEnv):
    """The PettingZoo face of a :class:`BatchedGame` with one copy (``self._game``)."""

    def __init__(self, game: BatchedGame, render_mode: str | None, task_id: str | None) -> None:
        super().__init__(render_mode, task_id)
        if game.num_envs != 1:
            raise ValueError(f"a single env plays one copy of the game, not {game.num_envs}")
        self._game = game
        self.possible_agents = list(game.agents)
        self.observation_spaces = dict(
            game.agent_observation_spaces or dict.fromkeys(self.possible_agents, game.observation_space)
        )
        self.action_spaces = dict(game.agent_action_spaces or dict.fromkeys(self.possible_agents, game.action_space))
        self._actions = ActionChecker(self.action_spaces)
        self.state_space = game.state_space
        self.max_cycles = game.max_cycles
        self._first = np.zeros(1, np.int64)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        self._game.reset(self._first, (self._seed(seed),))
        self.agents = self.possible_agents[:]
        if self.render_mode == "human":
            self.render()
        return dict(zip(self.possible_agents, self._game.agent_observations())), self._infos()

    def step(self, actions: dict[str, Any]):
        chosen = self._checked_actions(actions)
        game = self._game
        game.rngs = (self.np_random,)
        joint = game.one_copy_actions(chosen)
        refused = game.refused(joint)
        if refused is not None:
            agent = self.possible_agents[refused[1]]
            raise ValueError(
                f"action {chosen[refused[1]]} of {agent!r} is not available: {refused[2]}; "
                "see infos[agent]['action_mask']"
            )
        rewards, terminated, truncated = game.step(joint)
        agents = self.possible_agents
        ended_by_rules, timed_out = bool(terminated[0]), bool(truncated[0])
        if ended_by_rules or timed_out:
            self.agents = []
        obs = dict(zip(agents, game.agent_observations()))
        if self.render_mode == "human":
            self.render()
        return (
            obs,
            dict(zip(agents, rewards[0].tolist())),
            dict.fromkeys(agents, ended_by_rules),
            dict.fromkeys(agents, timed_out),
            self._infos(),
        )

    def state(self) -> np.ndarray:
        self._require_started("state()")
        return self._game.states()[0]

    def _infos(self) -> dict[str, dict[str, Any]]:
        masks = self._game.agent_action_masks()
        extra = self._game.infos()
        values = {key: value[0].item() if value[0].ndim == 0 else value[0] for key, value in extra.items()}
        if masks is None:  # continuous actions
            return {a: dict(values) for a in self.possible_agents}
        if not values:
            return {a: {"action_mask": m} for a, m in zip(self.possible_agents, masks)}
        return {a: {"action_mask": m, **values} for a, m in zip(self.possible_agents, masks)}

    def _render_frame(self) -> np.ndarray:
        return self._game.render_rgb(0)

    def _render_text(self) -> str:
        return self._game.render_ansi(0)

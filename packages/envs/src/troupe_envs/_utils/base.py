"""What every troupe env shares: spaces by agent, seeding, render dispatch, guards."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import logger, spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.viewer import Viewer, shown


class TroupeParallelEnv(ParallelEnv):
    """A ``ParallelEnv`` base: subclasses set the spaces and implement the game.

    Subclasses fill ``possible_agents``, ``observation_spaces``,
    ``action_spaces``, ``state_space`` and ``_actions`` (an
    :class:`ActionChecker` of their action spaces), call :meth:`_seed` at the
    start of ``reset`` and begin ``step`` with :meth:`_checked_actions`, and
    draw with :meth:`_render_frame` (and :meth:`_render_text` for ``"ansi"``).
    Every random draw of ``reset`` and ``step`` comes from :attr:`np_random`,
    handed to the game as an argument, so that saving its state and restoring
    it (in this env or a fresh one of the same task) replays what follows.
    """

    metadata: dict[str, Any]
    observation_spaces: dict[str, spaces.Space]
    action_spaces: dict[str, spaces.Space]
    _actions: ActionChecker

    def __init__(self, render_mode: str | None, task_id: str | None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.task_id = task_id
        self.agents: list[str] = []
        self._np_random: np.random.Generator | None = None
        #: the seed of :attr:`np_random`; None when it was assigned
        self.np_random_seed: int | None = None
        self._started = False
        self._viewer: Viewer | None = None

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator (Gymnasium's convention), made from fresh entropy on first use.

        ``reset(seed=s)`` replaces it; ``reset()`` continues it.  To resume a
        saved stream, set ``np_random.bit_generator.state`` or assign a
        generator, also before the first reset.
        """
        if self._np_random is None:
            self._np_random, self.np_random_seed = seeding.np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._np_random = value
        self.np_random_seed = None

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[self._check_agent(agent)]

    def render(self) -> np.ndarray | str | None:
        if self.render_mode is None:
            logger.warn(f"render() was called without a render_mode; pass one of {self.metadata['render_modes']}")
            return None
        self._require_started("render()")
        if self.render_mode == "ansi":
            return self._render_text()
        frame = self._render_frame()
        if self.render_mode == "rgb_array":
            return frame
        self._viewer = shown(self._viewer, self.task_id or self.metadata["name"], frame, self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # ---------------------------------------------------------------- for subclasses
    def _render_frame(self) -> np.ndarray:
        raise NotImplementedError

    def _render_text(self) -> str:
        raise NotImplementedError

    def _seed(self, seed: int | None) -> np.random.Generator:
        """Reseed on ``reset(seed=...)``; keep the stream otherwise (a fresh one on a first reset without a seed)."""
        if seed is not None:
            self._np_random, self.np_random_seed = seeding.np_random(seed)
        self._started = True
        return self.np_random

    def _checked_actions(self, actions: dict[str, Any]) -> list[Any]:
        """The live agents' actions in ``self.agents`` order, after checking that the episode runs.

        Raises ``RuntimeError`` before ``reset()`` and after the episode ended,
        and ``ValueError`` (from :class:`ActionChecker`) for bad actions, before
        anything in the game changes.
        """
        if not self.agents:
            raise RuntimeError(
                "step() called before reset()" if not self._started else "the episode is over; call reset() first"
            )
        return self._actions.joint(actions, self.agents)

    def _require_started(self, what: str) -> None:
        if not self._started:
            raise RuntimeError(f"{what} needs a running env: call reset() first")

    def _check_agent(self, agent: str) -> str:
        if agent not in self.action_spaces:
            raise ValueError(f"unknown agent {agent!r}; this env's agents are {self.possible_agents}")
        return agent

    def _describe(self, params: dict[str, Any]) -> str:
        """``<ClassName task_id: param=value, ...>`` for ``__repr__``."""
        text = ", ".join(f"{k}={v!r}" for k, v in params.items())
        head = f"{self.task_id}: " if self.task_id else ""
        return f"<{type(self).__name__} {head}{text or 'defaults'}>"

    @staticmethod
    def _changed(config: Any) -> dict[str, Any]:
        """The fields of a config dataclass that differ from its defaults."""
        defaults = type(config)()
        return {
            name: getattr(config, name)
            for name in config.parameter_names()
            if getattr(config, name) != getattr(defaults, name)
        }

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_viewer"] = None  # a pygame window does not pickle
        return state

    def __str__(self) -> str:
        return repr(self)

"""``num_envs`` copies of a task stepped together: the vector env of every vectorised family.

Arrays carry the copies on the first axis and the agents on the second:
observations ``[num_envs, n_agents, *obs_shape]`` (dict observations: a dict of
such arrays, as the game's ``array_observation_space`` describes), action masks
``[num_envs, n_agents, n_actions]`` (int8, ``infos["action_mask"]``), rewards,
terminations and truncations ``[num_envs, n_agents]``, ``state()``
``[num_envs, state_dim]``; actions ``[num_envs, n_agents]`` ints, or
``[num_envs, n_agents, d]`` floats where they are continuous (MPE; no masks
then).  Agents whose spaces differ (MPE) are padded to the largest:
``agent_observation_spaces`` and ``agent_action_spaces`` give each agent's own.

**Auto-reset, "same-step"** (Gymnasium 1.x's ``AutoresetMode.SAME_STEP``): on
the step where copy ``i``'s episode ends, its rewards, terminations and
truncations are those of the last step, and the observations, masks and
state returned are already the first of its next episode.  What the ended
episode ended with is in the infos: ``infos["final_obs"]``,
``infos["final_action_mask"]``, ``infos["final_state"]`` and ``final_<key>``
for each of the family's own infos, for every copy (a copy that did not end
has its current values there), and ``infos["_final"]`` marks the copies
whose episode ended.  A learner bootstraps from ``final_obs``/``final_state``
through a truncation and never sees a transition across episodes.

**Seeding**: copy ``i`` owns a generator (``np_randoms[i]``).
``reset(seed=s)`` seeds copy ``i`` with ``s + i``, so it plays the episodes
that the single env plays after ``reset(seed=s + i)`` followed by unseeded
resets; ``reset(seed=[s0, s1, ...])`` gives each copy its own seed (None
continues that copy's stream), ``reset()`` continues every stream.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode

from troupe_envs._utils.actions import BatchActionChecker
from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs._utils.batched import ALL, BatchedGame, Envs
from troupe_envs._utils.params import Params
from troupe_envs._utils.viewer import Viewer, shown

Seeds = int | Sequence[int | None] | None


class TroupeVectorEnv:
    """``num_envs`` copies of one task as arrays; build one with :func:`troupe_envs.make_vec`.

    A family subclasses it with its ``metadata`` and its game; everything
    else (spaces, checks, auto-reset, seeding, rendering) is here.
    """

    metadata: dict[str, Any]

    def __init__(
        self,
        game: BatchedGame,
        *,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
        config: Params | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']} or None")
        self.metadata = {**self.metadata, "autoreset_mode": AutoresetMode.SAME_STEP}
        self.render_mode = render_mode
        self.task_id = task_id
        self.num_envs = n = game.num_envs
        self._game = game
        self.config = config
        self.possible_agents = list(game.agents)
        self.agents = self.possible_agents[:]  # every copy always plays (it restarts when it ends)
        self.n_agents = len(self.possible_agents)
        self.max_cycles = game.max_cycles
        agent_obs, agent_act = game.observation_space, game.action_space
        #: one agent's spaces (the single env's ``observation_space(agent)``, ``action_space(agent)``)
        self.agent_observation_space, self.agent_action_space = agent_obs, agent_act
        #: each agent's own spaces (the single env's); observations, masks and continuous actions are padded to
        #: the ones above where they are smaller
        agents = self.possible_agents
        self.agent_observation_spaces = dict(game.agent_observation_spaces or dict.fromkeys(agents, agent_obs))
        self.agent_action_spaces = dict(game.agent_action_spaces or dict.fromkeys(agents, agent_act))
        #: one copy's spaces: every agent's observation, every agent's action, the global state
        self.single_observation_space = _stacked(game.array_observation_space, self.n_agents)
        self.single_state_space = game.state_space
        #: the batch's spaces
        self.observation_space = _stacked(self.single_observation_space, n)
        self.state_space = _stacked(game.state_space, n)
        if isinstance(agent_act, spaces.Box):
            self.single_action_space = _stacked(agent_act, self.n_agents)
            self.action_space = _stacked(self.single_action_space, n)
            self._check = BatchActionChecker(dict.fromkeys(agents, agent_act), n)
        elif isinstance(agent_act, spaces.MultiDiscrete):  # RWARE with message bits: [move, bit, bit, ...]
            self.single_action_space = spaces.MultiDiscrete(np.tile(agent_act.nvec, (self.n_agents, 1)))
            self.action_space = spaces.MultiDiscrete(np.tile(agent_act.nvec, (n, self.n_agents, 1)))
            self._check = BatchActionChecker(self.agent_action_spaces, n)
        else:
            sizes = np.array([space.n for space in self.agent_action_spaces.values()], np.int64)
            self.single_action_space = spaces.MultiDiscrete(sizes)
            self.action_space = spaces.MultiDiscrete(np.tile(sizes, (n, 1)))
            self._check = BatchActionChecker(self.agent_action_spaces, n)
        self.np_randoms: list[np.random.Generator | None] = [None] * n
        if seed is not None:
            self._seed(seed)
        self._all = np.arange(n)
        self._state: np.ndarray | None = None
        self._viewer: Viewer | None = None

    # ----------------------------------------------------------------- API
    def reset(self, seed: Seeds = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new episode in every copy: observations and infos (``action_mask`` and the family's)."""
        self._seed(seed)
        self._game.reset(self._all, self._generators(self._all))
        obs, state, infos = self._observe()
        self._state = state
        return obs, infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every copy; copies whose episode ends restart at once (see the module doc)."""
        if self._state is None:
            raise RuntimeError("step() called before reset()")
        game = self._game
        game.rngs = self.np_randoms
        actions = self._check(actions)
        refused = game.refused(actions)
        if refused is not None:
            env, j, why = refused
            raise ValueError(
                f"action {actions[env, j]} for agent {self.possible_agents[j]!r} in env {env} is not available: "
                f"{why}; see infos['action_mask'][{env}, {j}]"
            )
        rewards, terminated, truncated = game.step(actions)
        obs, state, extra = self._observe()
        final = {"final_obs": obs, "final_state": state, **{f"final_{key}": value for key, value in extra.items()}}
        ended = terminated | truncated
        if ended.any():
            envs = np.flatnonzero(ended)
            game.reset(envs, self._generators(envs))
            obs, state = _with_rows(obs, envs, game.observations(envs)), _with_rows(state, envs, game.states(envs))
            restarted = self._infos(envs)
            extra = {key: _with_rows(value, envs, restarted[key]) for key, value in extra.items()}
        self._state = state
        shape = (self.num_envs, self.n_agents)
        infos = {**extra, **final, "_final": ended}
        return (
            obs,
            rewards,
            np.broadcast_to(terminated[:, None], shape).copy(),
            np.broadcast_to(truncated[:, None], shape).copy(),
            infos,
        )

    def state(self) -> np.ndarray:
        """The global state of every copy, ``[num_envs, *single_state_space.shape]``."""
        if self._state is None:
            raise RuntimeError("state() needs a running env: call reset() first")
        return self._state.copy()

    def action_masks(self) -> np.ndarray:
        """The current action masks, ``[num_envs, n_agents, n_actions]`` int8 (as ``infos["action_mask"]``)."""
        if self._state is None:
            raise RuntimeError("action_masks() needs a running env: call reset() first")
        masks = self._game.action_masks()
        if masks is None:
            raise RuntimeError("action_masks(): this env's actions are continuous (Box) and have no masks")
        return masks

    def render(self, index: int = 0) -> np.ndarray | str | None:
        """Copy ``index`` drawn as the single env draws it (``rgb_array``, ``ansi``; ``human`` shows it)."""
        if self.render_mode is None:
            logger.warn(f"render() was called without a render_mode; pass one of {self.metadata['render_modes']}")
            return None
        if self._state is None:
            raise RuntimeError("render() needs a running env: call reset() first")
        if isinstance(index, bool) or not isinstance(index, int | np.integer) or not 0 <= index < self.num_envs:
            raise ValueError(f"render(index): index must be an int in 0..{self.num_envs - 1}, got {index!r}")
        if self.render_mode == "ansi":
            return self._game.render_ansi(int(index))
        frame = self._game.render_rgb(int(index))
        if self.render_mode == "rgb_array":
            return frame
        title = f"{self.task_id or self.metadata['name']} [{index}]"
        self._viewer = shown(self._viewer, title, frame, self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    @property
    def unwrapped(self) -> TroupeVectorEnv:
        return self

    # ------------------------------------------------------------- helpers
    def _observe(self) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        return self._game.observations(), self._game.states(), self._infos()

    def _infos(self, envs: Envs = ALL) -> dict[str, np.ndarray]:
        """The action masks of copies ``envs`` (discrete actions only) and the family's own infos."""
        masks = self._game.action_masks(envs)
        extra = self._game.infos(envs)
        return extra if masks is None else {"action_mask": masks, **extra}

    def _seed(self, seed: Seeds) -> None:
        if seed is None:
            return
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds: Sequence[int | None] = [int(seed) + i for i in range(self.num_envs)]
        elif isinstance(seed, Sequence) and not isinstance(seed, str) and len(seed) == self.num_envs:
            seeds = seed
        else:
            raise ValueError(
                f"seed must be an int (copy i gets seed + i), a sequence of {self.num_envs} ints or Nones, "
                f"or None; got {seed!r}"
            )
        for i, s in enumerate(seeds):
            if s is not None:
                self.np_randoms[i] = seeding.np_random(int(s))[0]

    def _generators(self, envs: np.ndarray) -> list[np.random.Generator]:
        rngs = self.np_randoms
        for i in envs.tolist():
            if rngs[i] is None:
                rngs[i] = seeding.np_random()[0]
        return [rngs[i] for i in envs.tolist()]  # type: ignore[misc]

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_viewer"] = None  # a pygame window does not pickle
        return state

    def __repr__(self) -> str:
        head = f"{self.task_id} " if self.task_id else ""
        params = ", ".join(f"{k}={v!r}" for k, v in self._changed_params().items()) or "defaults"
        return f"<{type(self).__name__} {head}x {self.num_envs}: {params}>"

    def _changed_params(self) -> dict[str, Any]:
        """The parameters ``repr`` names: those that differ from the defaults."""
        return TroupeParallelEnv._changed(self.config) if self.config is not None else {}


def _with_rows(batch: Any, envs: np.ndarray, rows: Any) -> Any:
    """A copy of ``batch`` (an array, or a dict of them) with its rows ``envs`` replaced by ``rows``."""
    if isinstance(batch, dict):
        return {key: _with_rows(value, envs, rows[key]) for key, value in batch.items()}
    out = batch.copy()
    out[envs] = rows
    return out


def _stacked(space: spaces.Space, count: int) -> spaces.Box | spaces.Dict:
    """``count`` copies of a ``Box`` (or of each ``Box`` of a ``Dict``) on a new leading axis."""
    if isinstance(space, spaces.Dict):
        return spaces.Dict({key: _stacked(sub, count) for key, sub in space.spaces.items()})
    if not isinstance(space, spaces.Box):
        raise TypeError(f"the vector env stacks Box spaces, not {space}")
    low = np.broadcast_to(space.low, (count, *space.shape))
    high = np.broadcast_to(space.high, (count, *space.shape))
    return spaces.Box(low, high, dtype=space.dtype)

"""A vector env that steps its copies as arrays (``troupe_envs.make_vec``), as the runner's :class:`VectorAdapter`.

**The array interface** (what ``troupe_envs.make_vec`` returns; a user's own
batched env plugs in by offering the same):

* ``num_envs`` (int), ``possible_agents`` (list of names), ``max_cycles``
  (the time limit, or pass ``episode_limit=`` to the model);
* ``agent_observation_space`` (one agent's ``Box``, or a ``Dict`` with an
  ``"observation"`` Box), ``agent_action_space`` (``Discrete``), the spaces
  every agent's arrays have (padded to the largest agent where they differ,
  masks 0 for the padding actions), and optionally ``agent_observation_spaces``
  and ``agent_action_spaces`` (each agent's own, a dict by name); optionally
  ``single_state_space`` (one copy's global state, a ``Box``) and ``state()``
  -> ``[num_envs, *state_shape]``;
* ``reset(seed=[s_0, ..., s_{E-1}])`` (``None`` entries continue a copy's
  random stream, ``seed=None`` all of them) -> ``(obs [E, N, ...], infos)``;
* ``step(actions [E, N])`` -> ``(obs, rewards [E, N], terminations [E, N],
  truncations [E, N], infos)`` with Gymnasium's "same-step" auto-reset:
  ``infos["action_mask"]`` ``[E, N, A]``, and for the copies whose episode
  ended (``infos["_final"]`` ``[E]``) what they ended with in
  ``infos["final_obs"]``, ``["final_action_mask"]``, ``["final_state"]``
  (and ``["final_battle_won"]`` where the env reports wins);
* optionally ``np_randoms``: each copy's ``numpy.random.Generator``, which
  makes a checkpointed run resume exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from troupe_baselines.common.env_adapter import (
    Transition,
    VectorAdapter,
    discrete_actions,
    episode_limit_of,
    required_limit,
    space_obs,
)


def _obs_array(obs: Any, n_envs: int, n_agents: int) -> np.ndarray:
    if isinstance(obs, dict):
        obs = obs["observation"]
    return np.asarray(obs, dtype=np.float32).reshape(n_envs, n_agents, -1)


class ArrayEnvAdapter(VectorAdapter):
    """The runner's view of an array vector env (see the module doc for the interface it needs)."""

    def __init__(self, vec: Any, episode_limit: int | None = None, with_state: bool = True) -> None:
        self.vec = vec
        self.agents = list(vec.possible_agents)
        self.n_agents = len(self.agents)
        self.n_envs = int(vec.num_envs)
        obs_space = space_obs(vec.agent_observation_space)
        if not isinstance(obs_space, spaces.Box):
            raise ValueError(f"the vector env's observations are {obs_space}; these algorithms need a Box")
        self.obs_dim = int(np.prod(obs_space.shape))
        # agents whose spaces differ come padded to the largest; their own spaces, where the env gives them
        own_obs = getattr(vec, "agent_observation_spaces", None) or dict.fromkeys(self.agents, obs_space)
        self.obs_sizes = [int(np.prod(space_obs(own_obs[a]).shape)) for a in self.agents]
        own_actions = getattr(vec, "agent_action_spaces", None) or dict.fromkeys(self.agents, vec.agent_action_space)
        self.agent_actions = discrete_actions(self.agents, [own_actions[a] for a in self.agents])
        self.n_actions = discrete_actions(["every agent"], [vec.agent_action_space])[0]
        state_space = getattr(vec, "single_state_space", None)
        self.has_state = isinstance(state_space, spaces.Box) and hasattr(vec, "state")
        self.state_dim = int(np.prod(state_space.shape)) if self.has_state else self.obs_dim * self.n_agents
        self.episode_limit = required_limit(episode_limit or episode_limit_of(vec))
        self.with_state = with_state
        self._restarted: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def reset(
        self, seeds: Sequence[int | None] | None = None, copies: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if copies is None:
            obs, infos = self.vec.reset(seed=None if seeds is None else list(seeds))
            self._restarted = None
            obs = _obs_array(obs, self.n_envs, self.n_agents)
            return obs, self._state(obs, self.vec.state() if self._reads_state else None), self._avail(infos)
        if seeds is not None or self._restarted is None:
            raise RuntimeError("an array vector env resets single copies only after their episodes ended")
        obs, state, avail = self._restarted
        return obs[copies], state[copies], avail[copies]

    def step(self, actions: np.ndarray) -> Transition:
        """The step's results; the copies that the env restarted at once (same-step auto-reset) keep the start of
        their next episode for :meth:`reset`."""
        obs, rewards, terminations, truncations, infos = self.vec.step(actions)
        terminated = np.asarray(terminations).any(axis=1)
        truncated = np.asarray(truncations).any(axis=1) & ~terminated
        obs = _obs_array(obs, self.n_envs, self.n_agents)
        state = self._state(obs, self.vec.state() if self._reads_state else None)
        avail = self._avail(infos)
        ended = np.asarray(infos["_final"], bool)
        won = np.full(self.n_envs, np.nan)
        if ended.any():
            self._restarted = (obs, state, avail)
            obs = _obs_array(infos["final_obs"], self.n_envs, self.n_agents)
            state = self._state(obs, infos.get("final_state") if self._reads_state else None)
            avail = self._avail(infos, "final_action_mask")
            if "final_battle_won" in infos:
                won[ended] = np.asarray(infos["final_battle_won"], np.float64)[ended]
        reward = np.asarray(rewards, np.float32)
        return Transition(obs, state, avail, reward, terminated, truncated, won)

    @property
    def _reads_state(self) -> bool:
        return self.has_state and self.with_state

    def _state(self, obs: np.ndarray, state: Any) -> np.ndarray:
        if state is not None:
            return np.asarray(state, np.float32).reshape(self.n_envs, self.state_dim)
        if self.has_state:  # not read: left zeros
            return np.zeros((self.n_envs, self.state_dim), np.float32)
        return obs.reshape(self.n_envs, -1)

    def _avail(self, infos: dict[str, Any], key: str = "action_mask") -> np.ndarray:
        if key not in infos:
            return np.ones((self.n_envs, self.n_agents, self.n_actions), bool)
        avail = np.asarray(infos[key]).astype(bool)
        none = ~avail.any(axis=2)
        if none.any():  # an agent with no legal action may only no-op
            avail[none, 0] = True
        return avail

    def rng_states(self) -> list | None:
        rngs = getattr(self.vec, "np_randoms", None)
        if rngs is None or not all(isinstance(g, np.random.Generator) for g in rngs):
            return None
        return [g.bit_generator.state for g in rngs]

    def set_rng_states(self, states: list) -> None:
        rngs = self.vec.np_randoms
        for i, state in enumerate(states):
            if not isinstance(rngs[i], np.random.Generator):
                rngs[i] = np.random.Generator(np.random.PCG64())
            rngs[i].bit_generator.state = state

    def close(self) -> None:
        self.vec.close()

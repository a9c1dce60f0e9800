"""The envs a model trains on, as one batch of copies with arrays ``[env, agent, ...]`` and auto-reset.

Every env reaches the episode runner through a :class:`VectorAdapter`: a
list of PettingZoo ``ParallelEnv`` copies (:class:`MultiAgentEnvAdapter`), or
a vector env that already steps its copies as arrays, such as
``troupe_envs.make_vec`` (:class:`~troupe_baselines.common.array_adapter.ArrayEnvAdapter`).
Both present the same arrays: ``step`` steps every copy and returns what
the step led to (for a copy whose episode ended, what it ended with), and
``reset(copies=...)`` starts the next episode of the copies the runner names,
so that the runner resets a copy when it goes on playing it and not before
(Gymnasium's "disabled" auto-reset mode with a reset mask).

Observations are flattened and zero-padded to the longest agent observation,
action sets padded to the largest ``Discrete`` space (padding is masked out),
as EPyMARL does.  An AEC env is converted with PettingZoo's ``aec_to_parallel``
(which gives back the parallel env that an AEC wrapper holds).  Masks come
from ``infos[agent]["action_mask"]`` or a dict observation's
``"action_mask"``.  The global state is ``env.state()`` when the env declares
a ``state_space``, otherwise the concatenated padded observations.  An agent
that leaves before the episode ends reads as zeros and may only take action 0.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import aec_to_parallel

from troupe_baselines.common.save_util import ModelFileError


class Transition(NamedTuple):
    """One step of every copy: what it led to (for a copy whose episode ended, what the episode ended with)."""

    obs: np.ndarray  # [E, N, obs_dim] float32
    state: np.ndarray  # [E, state_dim] float32
    avail: np.ndarray  # [E, N, n_actions] bool
    reward: np.ndarray  # [E, N] float32
    terminated: np.ndarray  # [E] bool: a terminal state (wins over a time-out)
    truncated: np.ndarray  # [E] bool: the episode ended without one (the time limit)
    won: np.ndarray  # [E] float: 1/0 where an ended episode reported ``battle_won``, NaN elsewhere


class VectorAdapter:
    """What the runner needs of its envs: their sizes, ``reset`` and an auto-resetting ``step``."""

    agents: list[str]
    n_agents: int
    obs_sizes: list[int]  # each agent's own observation size (the rest of obs_dim is padding)
    obs_dim: int
    agent_actions: list[int]  # each agent's own number of actions (the rest of n_actions is padding)
    n_actions: int
    has_state: bool
    state_dim: int
    episode_limit: int
    n_envs: int
    with_state: bool  # False: state() is not read (left zeros) for users that never need it

    def reset(
        self, seeds: Sequence[int | None] | None = None, copies: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Start a new episode in every copy (copy ``e`` seeded with ``seeds[e]``), or in ``copies`` only (whose
        episodes ended; their own random streams go on): ``(obs, state, avail)`` of those copies."""
        raise NotImplementedError

    def step(self, actions: np.ndarray) -> Transition:
        """Step every copy with ``actions [env, agent]``; copies whose episode ended must be reset first."""
        raise NotImplementedError

    def rng_states(self) -> list | None:
        """The copies' generator states, for resuming (``None`` where the envs do not expose them)."""
        return None

    def set_rng_states(self, states: list) -> None:
        """Put back :meth:`rng_states`."""
        raise NotImplementedError

    def close(self) -> None:
        return None

    def _blank(self, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            np.zeros((count, self.n_agents, self.obs_dim), np.float32),
            np.zeros((count, self.state_dim), np.float32),
            np.zeros((count, self.n_agents, self.n_actions), bool),
        )

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}({self.n_envs} envs, agents={self.agents}, obs_dim={self.obs_dim}, "
            f"n_actions={self.n_actions}, state_dim={self.state_dim}, episode_limit={self.episode_limit})"
        )


def _obs_part(obs: Any) -> np.ndarray:
    if isinstance(obs, dict):
        obs = obs["observation"]
    return np.asarray(obs, dtype=np.float32).reshape(-1)


def space_obs(space: spaces.Space) -> spaces.Space:
    if isinstance(space, spaces.Dict) and "observation" in space.spaces:
        return space.spaces["observation"]
    return space


def discrete_actions(agents: Sequence[str], action_spaces: Sequence[spaces.Space]) -> list[int]:
    """Each agent's number of actions; a clear error for a space these algorithms cannot act in."""
    for agent, space in zip(agents, action_spaces):
        if not isinstance(space, spaces.Discrete):
            raise ValueError(f"agent {agent!r} has action space {space}; these algorithms need Discrete actions")
    return [int(s.n) for s in action_spaces]


def as_parallel(env: ParallelEnv | AECEnv) -> ParallelEnv:
    """``env`` as a parallel env: an AEC env through ``aec_to_parallel``, where PettingZoo allows it."""
    if not isinstance(env, AECEnv):
        return env
    if not env.metadata.get("is_parallelizable", False):
        raise ValueError(
            f"{env} is an AEC env that PettingZoo cannot step as a parallel one (its metadata has no "
            '"is_parallelizable": True); pass a PettingZoo ParallelEnv, or a factory making one'
        )
    return aec_to_parallel(env)


def episode_limit_of(env: Any) -> int | None:
    for target in (env, getattr(env, "unwrapped", None), getattr(env, "env", None)):
        limit = getattr(target, "max_cycles", None)
        if isinstance(limit, int) and limit > 0:
            return limit
    return None


def required_limit(limit: int | None) -> int:
    if limit is None:
        raise ValueError("cannot tell the env's episode limit; pass episode_limit= (the time limit in steps)")
    return limit


class MultiAgentEnvAdapter(VectorAdapter):
    """``n_envs`` copies of a PettingZoo parallel env stepped together, one after the other."""

    def __init__(
        self,
        env_fns: Sequence[Callable[[], ParallelEnv | AECEnv]] | ParallelEnv | AECEnv,
        episode_limit: int | None = None,
        with_state: bool = True,
    ):
        """``with_state=False`` skips ``state()`` (left zeros) for users that never read it: acting, IA2C."""
        if isinstance(env_fns, (ParallelEnv, AECEnv)):
            envs = [as_parallel(env_fns)]
        else:
            envs = [as_parallel(fn()) for fn in env_fns]
        if not envs:
            raise ValueError("the adapter needs at least one env")
        self.envs = envs
        first = envs[0]
        self.agents = list(first.possible_agents)
        self.n_agents = len(self.agents)
        obs_spaces = [space_obs(first.observation_space(a)) for a in self.agents]
        self.agent_actions = discrete_actions(self.agents, [first.action_space(a) for a in self.agents])
        self.n_actions = max(self.agent_actions)
        self.obs_sizes = [int(np.prod(s.shape)) for s in obs_spaces]
        self.obs_dim = max(self.obs_sizes)
        state_space = getattr(first, "state_space", None)
        self.has_state = isinstance(state_space, spaces.Box)
        self.state_dim = int(np.prod(state_space.shape)) if self.has_state else self.obs_dim * self.n_agents
        self.episode_limit = required_limit(episode_limit or episode_limit_of(first))
        self.n_envs = len(envs)
        self.with_state = with_state

    # ------------------------------------------------------------------ api
    def reset(
        self, seeds: Sequence[int | None] | None = None, copies: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        which = range(self.n_envs) if copies is None else copies.tolist()
        obs, state, avail = self._blank(len(which))
        for k, e in enumerate(which):
            o, infos = self.envs[e].reset(seed=None if seeds is None else seeds[e])
            self._write(k, self.envs[e], o, infos, obs, state, avail)
        return obs, state, avail

    def step(self, actions: np.ndarray) -> Transition:
        obs, state, avail = self._blank(self.n_envs)
        reward = np.zeros((self.n_envs, self.n_agents), np.float32)
        terminated = np.zeros(self.n_envs, bool)
        truncated = np.zeros(self.n_envs, bool)
        won = np.full(self.n_envs, np.nan)
        for e, env in enumerate(self.envs):
            live = list(env.agents)
            joint = {a: int(actions[e, i]) for i, a in enumerate(self.agents) if a in live}
            o, r, term, _trunc, infos = env.step(joint)
            for i, agent in enumerate(self.agents):
                if agent in r:
                    reward[e, i] = r[agent]
            self._write(e, env, o, infos, obs, state, avail)
            if not env.agents:
                terminated[e] = bool(any(term.values()))  # a true terminal state wins over a time-out
                truncated[e] = not terminated[e]
                flags = [inf["battle_won"] for inf in infos.values() if isinstance(inf, dict) and "battle_won" in inf]
                if flags:
                    won[e] = float(any(flags))
        return Transition(obs, state, avail, reward, terminated, truncated, won)

    def _write(self, e: int, env: ParallelEnv, o: dict, infos: dict, obs, state, avail) -> None:
        for i, agent in enumerate(self.agents):
            if agent in o:
                flat = _obs_part(o[agent])
                obs[e, i, : flat.size] = flat
                mask = None
                if isinstance(o[agent], dict) and "action_mask" in o[agent]:
                    mask = o[agent]["action_mask"]
                elif isinstance(infos.get(agent), dict) and "action_mask" in infos[agent]:
                    mask = infos[agent]["action_mask"]
                n = self.agent_actions[i]
                avail[e, i, :n] = True if mask is None else np.asarray(mask, dtype=bool)[:n]
                if not avail[e, i].any():
                    avail[e, i, 0] = True
            else:
                avail[e, i, 0] = True  # a finished agent may only no-op
        if not self.with_state:
            return
        if self.has_state:
            state[e] = np.asarray(env.state(), dtype=np.float32).reshape(-1)
        else:
            state[e] = obs[e].reshape(-1)

    def rng_states(self) -> list | None:
        """The envs' ``np_random`` generator states (PettingZoo's convention; troupe_envs have one)."""
        states = []
        for env in self.envs:
            rng = getattr(getattr(env, "unwrapped", env), "np_random", None)
            if not isinstance(rng, np.random.Generator):
                return None
            states.append(rng.bit_generator.state)
        return states

    def set_rng_states(self, states: list) -> None:
        """Put back :meth:`rng_states` (an env not reset yet gets a generator to hold the state)."""
        for env, state in zip(self.envs, states):
            target = getattr(env, "unwrapped", env)
            if not isinstance(target.np_random, np.random.Generator):
                target.np_random = np.random.default_rng()
            target.np_random.bit_generator.state = state

    def close(self) -> None:
        for env in self.envs:
            env.close()


def is_array_env(env: Any) -> bool:
    """Whether ``env`` steps its copies as arrays (``troupe_envs.make_vec``'s interface; see array_adapter)."""
    return isinstance(getattr(env, "num_envs", None), int) and hasattr(env, "agent_action_space")


def env_copies(env: Any) -> int | None:
    """The copies that a vector env or an adapter brings (``None`` for single envs, factories and lists)."""
    if isinstance(env, VectorAdapter):
        return env.n_envs
    return env.num_envs if is_array_env(env) else None


def adapt(env: Any, episode_limit: int | None, n_envs: int, with_state: bool, training: bool) -> VectorAdapter:
    """What a model was given as an adapter: an adapter as it is, a vector env, a list of factories, or one
    factory or env.

    A factory (a callable that makes the env) gives ``n_envs`` copies; one env
    is fine for evaluation, and for training when ``n_envs`` is 1; a vector
    env brings its own copies.
    """
    if isinstance(env, VectorAdapter):
        return env
    if is_array_env(env):
        from troupe_baselines.common.array_adapter import ArrayEnvAdapter

        return ArrayEnvAdapter(env, episode_limit, with_state)
    if isinstance(env, (list, tuple)):
        return MultiAgentEnvAdapter(env, episode_limit, with_state)
    if callable(env) and not hasattr(env, "reset"):
        return MultiAgentEnvAdapter([env for _ in range(n_envs)], episode_limit, with_state)
    if training and n_envs != 1:
        raise ValueError(
            f"the model steps n_envs={n_envs} envs together: pass a factory (a callable making the env), "
            "a list of factories or a vector env (troupe_envs.make_vec) instead of one env, or set n_envs=1"
        )
    return MultiAgentEnvAdapter(env, episode_limit, with_state)


def check_spaces(spaces: Any, adapter: VectorAdapter, where: Any) -> None:
    """Raise ``ModelFileError`` unless ``adapter``'s agents and sizes are those of a model's ``spaces``."""
    got = (tuple(adapter.agents), adapter.obs_dim, adapter.n_actions, adapter.state_dim)
    if spaces.agent_actions and tuple(adapter.agent_actions) != spaces.agent_actions:
        got = (*got, tuple(adapter.agent_actions))
    want = (spaces.agents, spaces.obs_dim, spaces.n_actions, spaces.state_dim)
    if got != want:
        raise ModelFileError(where, f"was trained on agents/obs/actions/state {want}, the env has {got}")

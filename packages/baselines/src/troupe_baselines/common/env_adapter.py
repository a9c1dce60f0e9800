"""Any PettingZoo ``ParallelEnv`` as batched arrays with an explicit agent axis.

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
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import aec_to_parallel

from troupe_baselines.common.save_util import ModelFileError


def _obs_part(obs: Any) -> np.ndarray:
    if isinstance(obs, dict):
        obs = obs["observation"]
    return np.asarray(obs, dtype=np.float32).reshape(-1)


def _space_obs(space: spaces.Space) -> spaces.Space:
    if isinstance(space, spaces.Dict) and "observation" in space.spaces:
        return space.spaces["observation"]
    return space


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


def episode_limit_of(env: ParallelEnv) -> int | None:
    for target in (env, getattr(env, "unwrapped", None), getattr(env, "env", None)):
        limit = getattr(target, "max_cycles", None)
        if isinstance(limit, int) and limit > 0:
            return limit
    return None


class MultiAgentEnvAdapter:
    """Steps ``n_envs`` copies of a PettingZoo parallel env together; arrays are ``[env, agent, ...]``."""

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
        obs_spaces = [_space_obs(first.observation_space(a)) for a in self.agents]
        act_spaces = [first.action_space(a) for a in self.agents]
        for agent, space in zip(self.agents, act_spaces):
            if not isinstance(space, spaces.Discrete):
                raise ValueError(f"agent {agent!r} has action space {space}; these algorithms need Discrete actions")
        self.obs_sizes = [int(np.prod(s.shape)) for s in obs_spaces]
        self.obs_dim = max(self.obs_sizes)
        self.agent_actions = [int(s.n) for s in act_spaces]
        self.n_actions = max(self.agent_actions)
        state_space = getattr(first, "state_space", None)
        self.has_state = isinstance(state_space, spaces.Box)
        self.state_dim = int(np.prod(state_space.shape)) if self.has_state else self.obs_dim * self.n_agents
        limit = episode_limit or episode_limit_of(first)
        if limit is None:
            raise ValueError("cannot tell the env's episode limit; pass episode_limit= (the time limit in steps)")
        self.episode_limit = limit
        self.n_envs = len(envs)
        self.with_state = with_state
        self.running = np.zeros(self.n_envs, bool)

    # ------------------------------------------------------------------ api
    def reset(self, seeds: Sequence[int | None] | None = None, envs: Sequence[int] | None = None):
        """Reset every env (or those numbered in ``envs``); returns ``(obs, state, avail)`` for all envs.

        ``seeds`` holds one seed per env (indexed by env number); the rows of envs not reset are zeros.
        """
        obs = np.zeros((self.n_envs, self.n_agents, self.obs_dim), np.float32)
        state = np.zeros((self.n_envs, self.state_dim), np.float32)
        avail = np.zeros((self.n_envs, self.n_agents, self.n_actions), bool)
        for e in range(self.n_envs) if envs is None else envs:
            env = self.envs[e]
            o, infos = env.reset(seed=None if seeds is None else seeds[e])
            self._write(e, env, o, infos, obs, state, avail)
            self.running[e] = True
        return obs, state, avail

    def step(self, actions: np.ndarray):
        """Step the running envs with ``actions [env, agent]``.

        Returns ``(obs, state, avail, reward [env, agent], terminated [env], truncated [env], info)``;
        envs that are not running return zeros and do not move.
        """
        obs = np.zeros((self.n_envs, self.n_agents, self.obs_dim), np.float32)
        state = np.zeros((self.n_envs, self.state_dim), np.float32)
        avail = np.zeros((self.n_envs, self.n_agents, self.n_actions), bool)
        reward = np.zeros((self.n_envs, self.n_agents), np.float32)
        terminated = np.zeros(self.n_envs, bool)
        truncated = np.zeros(self.n_envs, bool)
        info: list[dict] = [{} for _ in self.envs]
        for e, env in enumerate(self.envs):
            if not self.running[e]:
                continue
            live = list(env.agents)
            joint = {a: int(actions[e, i]) for i, a in enumerate(self.agents) if a in live}
            o, r, term, _trunc, infos = env.step(joint)
            for i, agent in enumerate(self.agents):
                if agent in r:
                    reward[e, i] = r[agent]
            ended = not env.agents
            if ended:
                terminated[e] = bool(any(term.values()))  # a true terminal state wins over a time-out
                truncated[e] = not terminated[e]
                self.running[e] = False
            won = [inf.get("battle_won") for inf in infos.values() if isinstance(inf, dict) and "battle_won" in inf]
            if won:
                info[e]["battle_won"] = bool(any(won))
            self._write(e, env, o, infos, obs, state, avail)
        return obs, state, avail, reward, terminated, truncated, info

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
        """The envs' ``np_random`` generator states (PettingZoo's convention; troupe_envs have one), for resuming."""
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


def adapt(
    env: Any,
    episode_limit: int | None,
    n_envs: int,
    with_state: bool,
    training: bool,
) -> MultiAgentEnvAdapter:
    """What a model was given as an adapter: an adapter as it is, a list of factories, or one factory or env.

    A factory (a callable that makes the env) gives ``n_envs`` copies; one env
    is fine for evaluation, and for training when ``n_envs`` is 1.
    """
    if isinstance(env, MultiAgentEnvAdapter):
        return env
    if isinstance(env, (list, tuple)):
        return MultiAgentEnvAdapter(env, episode_limit, with_state)
    if callable(env) and not hasattr(env, "reset"):
        return MultiAgentEnvAdapter([env for _ in range(n_envs)], episode_limit, with_state)
    if training and n_envs != 1:
        raise ValueError(
            f"the model steps n_envs={n_envs} envs together: pass a factory "
            "(a callable making the env) or a list of factories instead of one env, or set n_envs=1"
        )
    return MultiAgentEnvAdapter(env, episode_limit, with_state)


def check_spaces(spaces: Any, adapter: MultiAgentEnvAdapter, where: Any) -> None:
    """Raise ``ModelFileError`` unless ``adapter``'s agents and sizes are those of a model's ``spaces``."""
    got = (tuple(adapter.agents), adapter.obs_dim, adapter.n_actions, adapter.state_dim)
    if spaces.agent_actions and tuple(adapter.agent_actions) != spaces.agent_actions:
        got = (*got, tuple(adapter.agent_actions))
    want = (spaces.agents, spaces.obs_dim, spaces.n_actions, spaces.state_dim)
    if got != want:
        raise ModelFileError(where, f"was trained on agents/obs/actions/state {want}, the env has {got}")

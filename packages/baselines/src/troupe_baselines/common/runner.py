"""The episode runner: plays a policy in an adapter's envs, whole episodes or segments (EPyMARL's runners).

One runner owns one :class:`MultiAgentEnvAdapter` and, for segment
collection, where the last segment stopped (the envs' last observations, the
policy's recurrent state, the returns so far).  It steps every env with one
call of the policy per step, for the whole batch, and writes the arrays of an
:class:`~troupe_baselines.common.records.Episodes` in place.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from troupe_baselines.common.buffers import EpisodeBatch
from troupe_baselines.common.env_adapter import MultiAgentEnvAdapter
from troupe_baselines.common.records import Episodes

# (obs [E, N, D], avail [E, N, A], hidden, mode) -> (actions [E, N], hidden)
PolicyStep = Callable[[np.ndarray, np.ndarray, Any, str], tuple[np.ndarray, Any]]


@dataclasses.dataclass
class _Carry:
    """Where segment collection stopped: the envs' last observations and the policy's state."""

    obs: np.ndarray
    state: np.ndarray
    avail: np.ndarray
    hidden: np.ndarray | None
    returns: np.ndarray  # [E] team return so far of the episode in progress
    steps: np.ndarray  # [E] its steps so far


class EpisodeRunner:
    """Collects episodes (or ``segment``-step pieces of them) from every env of ``env`` at once."""

    def __init__(
        self, env: MultiAgentEnvAdapter, hidden_dim: int, use_rnn: bool, reward_scalarisation: str = "sum"
    ) -> None:
        self.env = env
        self.hidden_dim, self.use_rnn, self.reward_scalarisation = hidden_dim, use_rnn, reward_scalarisation
        self._carry: _Carry | None = None

    def end_segments(self) -> None:
        """Forget where segment collection stopped: the next collection resets every env."""
        self._carry = None

    def run(self, policy_step: PolicyStep, mode: str, seed: int | None = None, segment: int | None = None) -> Episodes:
        """One episode in every env (``seed`` reseeds env ``e`` with ``seed + e`` first), or one segment.

        With ``segment`` every env plays at most that many steps of its episode
        and the next call goes on where this one stopped, as A2C's ``n_steps``;
        envs whose episode ended are reset first.  Whole episodes end the
        segments in progress.
        """
        env = self.env
        E, n = env.n_envs, len(env.agents)
        carry = self._carry if segment is not None else None
        self._carry = None
        if carry is None:
            obs, state, avail = env.reset(None if seed is None else [seed + e for e in range(E)])
            rnn = segment is not None and self.use_rnn
            hidden = np.zeros((E, n, self.hidden_dim), np.float32) if rnn else None
            earlier, episode_steps = np.zeros(E), np.zeros(E, int)
        else:
            obs, state, avail, hidden = carry.obs, carry.state, carry.avail, carry.hidden
            earlier, episode_steps = carry.returns, carry.steps
            ended = np.flatnonzero(~env.running)
            if ended.size:
                fresh = env.reset(envs=ended)
                for old, new in zip((obs, state, avail), fresh):
                    old[ended] = new[ended]
                earlier[ended], episode_steps[ended] = 0, 0
                if hidden is not None:
                    hidden[ended] = 0
        initial_hidden = None if hidden is None else hidden.copy()
        T = env.episode_limit if segment is None else segment
        ep_obs = np.zeros((E, T + 1, n, env.obs_dim), np.float32)
        ep_state = np.zeros((E, T + 1, env.state_dim), np.float32)
        ep_avail = np.zeros((E, T + 1, n, env.n_actions), bool)
        ep_act = np.zeros((E, T, n), np.int64)
        ep_rew = np.zeros((E, T, n), np.float32)
        ep_term = np.zeros((E, T), bool)
        ep_obs[:, 0], ep_state[:, 0], ep_avail[:, 0] = obs, state, avail
        lengths = np.zeros(E, int)
        infos: list[dict] = [{} for _ in range(E)]
        for t in range(T):
            running = env.running.copy()
            if not running.any():
                break
            actions, hidden = policy_step(obs, avail, hidden, mode)
            obs, state, avail, reward, terminated, _truncated, info = env.step(actions)
            live = slice(None) if running.all() else np.flatnonzero(running)  # a slice is the cheaper index
            ep_act[live, t], ep_rew[live, t], ep_term[live, t] = actions[live], reward[live], terminated[live]
            ep_obs[live, t + 1], ep_state[live, t + 1], ep_avail[live, t + 1] = obs[live], state[live], avail[live]
            lengths[live] = t + 1
            for e, step_info in enumerate(info):
                if step_info and running[e]:
                    infos[e] = step_info
        episode_steps += lengths
        if (env.running & (episode_steps >= env.episode_limit)).any():
            raise RuntimeError(
                f"an episode ran past the episode limit of {env.episode_limit} steps; pass episode_limit= to the model"
            )
        t_max = int(lengths.max())
        filled = np.arange(T)[None, :] < lengths[:, None]
        batch = EpisodeBatch(
            ep_obs[:, : t_max + 1],
            ep_state[:, : t_max + 1],
            ep_avail[:, : t_max + 1],
            ep_act[:, :t_max],
            ep_rew[:, :t_max],
            ep_term[:, :t_max],
            filled[:, :t_max],
        )
        episodes = Episodes(batch, lengths, infos, self.reward_scalarisation)
        if segment is not None:
            episodes.finished, episodes.earlier_returns, episodes.initial_hidden = ~env.running, earlier, initial_hidden
            hidden = hidden if self.use_rnn else None  # an MLP's "hidden" is only its activations
            self._carry = _Carry(obs, state, avail, hidden, earlier + episodes.returns, episode_steps)
        return episodes

    def __repr__(self) -> str:
        where = "between episodes" if self._carry is None else "in mid-segment"
        return f"EpisodeRunner({self.env.n_envs} envs, {where})"

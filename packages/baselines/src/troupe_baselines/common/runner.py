"""The episode runner: plays a policy in a batch of auto-resetting env copies (EPyMARL's runners, batched).

One runner owns one :class:`~troupe_baselines.common.env_adapter.VectorAdapter`
(single PettingZoo envs or an array vector env: one collection path) and one
open row per copy: the episode, or the piece of it, that the copy is playing,
with the policy's recurrent state.  Each step is one call of the policy for
every copy and a few array writes; no copy ever waits: a copy whose episode
ends starts its next one at once, unless the collection stops there (then
the next collection resets it, so that the env's random stream is where an
uninterrupted run would have it, and a checkpoint between collections loses
nothing).

A collection stops

* with ``segment=k``: after ``k`` steps of every copy (A2C's ``n_steps``);
* otherwise: once every copy has finished at least one episode in it.

It returns every episode that finished in it, whole, and with
``pieces=True`` (on-policy learning: every step is used once, by the policy
that played it) also the unfinished rest of each row, as a piece to bootstrap
from; the next collection goes on from there.  Without ``pieces`` (replay
buffers, evaluations) unfinished episodes stay open and are returned whole by
a later collection.  With one copy both rules give exactly one whole episode
per collection.  :meth:`EpisodeRunner.end_episodes` forgets the open rows:
the next collection resets every copy (a checkpoint does this, since an
env's state in mid-episode cannot be saved).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from troupe_baselines.common.buffers import EpisodeBatch
from troupe_baselines.common.env_adapter import VectorAdapter
from troupe_baselines.common.records import Episodes

# (obs [E, N, D], avail [E, N, A], hidden, mode) -> (actions [E, N], hidden)
PolicyStep = Callable[[np.ndarray, np.ndarray, Any, str], tuple[np.ndarray, Any]]


@dataclasses.dataclass
class _Rows:
    """One open row per copy (``[E, T + 1, ...]`` observations, ``[E, T, ...]`` steps) and where each stands."""

    obs: np.ndarray
    state: np.ndarray
    avail: np.ndarray
    actions: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    t: np.ndarray  # [E] steps in each row
    fresh: np.ndarray  # [E] bool: the row starts at its episode's start
    earlier: np.ndarray  # [E] the team return of the episode before the row
    episode_steps: np.ndarray  # [E] steps of the episode so far
    hidden0: np.ndarray | None  # [E, N, H] the policy's state at each row's start
    hidden: np.ndarray | None  # [E, N, H] its state now
    current: tuple[np.ndarray, np.ndarray, np.ndarray]  # the obs, state and avail to act on
    pending: np.ndarray  # [E] bool: the copy's episode ended and it waits for its reset

    @property
    def capacity(self) -> int:
        return self.actions.shape[1]


class EpisodeRunner:
    """Collects episodes (or pieces of them) from every copy of ``env`` at once."""

    def __init__(self, env: VectorAdapter, hidden_dim: int, use_rnn: bool, reward_scalarisation: str = "sum") -> None:
        self.env = env
        self.hidden_dim, self.use_rnn, self.reward_scalarisation = hidden_dim, use_rnn, reward_scalarisation
        self._rows: _Rows | None = None
        self._all = np.arange(env.n_envs)

    def end_episodes(self) -> None:
        """Forget the open rows: the next collection resets every copy."""
        self._rows = None

    def run(
        self,
        policy_step: PolicyStep,
        mode: str,
        seed: int | Sequence[int] | None = None,
        segment: int | None = None,
        pieces: bool = False,
    ) -> Episodes:
        """One collection (see the module doc); ``seed`` reseeds copy ``e`` with ``seed + e`` (or ``seed[e]``)
        when it resets them."""
        env = self.env
        capacity = segment if segment is not None else env.episode_limit
        rows = self._rows
        if rows is None or rows.capacity != capacity:
            rows = self._rows = self._open(capacity, seed)
        elif rows.pending.any():
            self._reset(rows, np.flatnonzero(rows.pending))
        pieces = pieces or segment is not None  # a segment's rows are always returned
        i, limit = self._all, env.episode_limit
        out: list[dict[str, np.ndarray]] = []
        done_once = np.zeros(env.n_envs, bool)
        played = 0
        while True:
            obs, _state, avail = rows.current
            actions, hidden = policy_step(obs, avail, rows.hidden, mode)
            if self.use_rnn:
                rows.hidden = hidden
            step = env.step(actions)
            t = rows.t
            rows.actions[i, t], rows.reward[i, t], rows.terminated[i, t] = actions, step.reward, step.terminated
            rows.obs[i, t + 1], rows.state[i, t + 1], rows.avail[i, t + 1] = step.obs, step.state, step.avail
            rows.t += 1
            rows.episode_steps += 1
            ended = step.terminated | step.truncated
            if ((rows.episode_steps >= limit) & ~ended).any():
                raise RuntimeError(
                    f"an episode ran past the episode limit of {limit} steps; pass episode_limit= to the model"
                )
            for now, new in zip(rows.current, (step.obs, step.state, step.avail)):
                np.copyto(now, new)  # the runner's own arrays: it writes resets into them
            copies = np.flatnonzero(ended) if ended.any() else None
            if copies is not None:
                out.append(self._take(rows, copies, finished=True, won=step.won[copies]))
                rows.t[copies] = 0  # taken: the row is empty until the copy is reset
                rows.pending[copies] = True
                done_once[copies] = True
            played += 1
            if played == segment or (segment is None and done_once.all()):
                break
            if copies is not None:
                self._reset(rows, copies)
        if pieces:
            open_rows = np.flatnonzero(rows.t > 0)
            if open_rows.size:
                piece = self._take(rows, open_rows, finished=False, won=np.full(open_rows.size, np.nan))
                out.append(piece)
                rows.earlier[open_rows] += piece["returns"]
                self._restart(rows, open_rows, new_episode=False)
        return self._episodes(out)

    # ------------------------------------------------------------------ rows
    def _reset(self, rows: _Rows, copies: np.ndarray) -> None:
        """The next episode of ``copies`` (from their envs' own random streams) in their rows."""
        fresh = self.env.reset(copies=copies)
        for now, new in zip(rows.current, fresh):
            now[copies] = new
        rows.pending[copies] = False
        self._restart(rows, copies, new_episode=True)

    def _open(self, capacity: int, seed: int | Sequence[int] | None) -> _Rows:
        """Fresh rows: every copy reset (copy ``e`` seeded with ``seed + e``, or ``seed[e]``)."""
        env = self.env
        E, n = env.n_envs, env.n_agents
        seeds = seed if seed is None or isinstance(seed, Sequence) else [seed + e for e in range(E)]
        obs, state, avail = env.reset(seeds)
        hidden = np.zeros((E, n, self.hidden_dim), np.float32) if self.use_rnn else None
        rows = _Rows(
            obs=np.zeros((E, capacity + 1, n, env.obs_dim), np.float32),
            state=np.zeros((E, capacity + 1, env.state_dim), np.float32),
            avail=np.zeros((E, capacity + 1, n, env.n_actions), bool),
            actions=np.zeros((E, capacity, n), np.int64),
            reward=np.zeros((E, capacity, n), np.float32),
            terminated=np.zeros((E, capacity), bool),
            t=np.zeros(E, np.int64),
            fresh=np.ones(E, bool),
            earlier=np.zeros(E),
            episode_steps=np.zeros(E, np.int64),
            hidden0=None if hidden is None else hidden.copy(),
            hidden=hidden,
            current=(obs.copy(), state.copy(), avail.copy()),
            pending=np.zeros(E, bool),
        )
        rows.obs[:, 0], rows.state[:, 0], rows.avail[:, 0] = obs, state, avail
        return rows

    def _take(self, rows: _Rows, copies: np.ndarray, finished: bool, won: np.ndarray) -> dict[str, np.ndarray]:
        """Copies of the rows of ``copies`` (zeros past each row's end, as the rows keep them)."""
        lengths = rows.t[copies].copy()
        reward = rows.reward[copies]
        per_step = reward.mean(axis=2) if self.reward_scalarisation == "mean" else reward.sum(axis=2)
        return {
            "obs": rows.obs[copies],
            "state": rows.state[copies],
            "avail": rows.avail[copies],
            "actions": rows.actions[copies],
            "reward": reward,
            "terminated": rows.terminated[copies],
            "lengths": lengths,
            "returns": per_step.sum(axis=1),
            "finished": np.full(copies.size, finished),
            "fresh": rows.fresh[copies],
            "earlier": rows.earlier[copies],
            "hidden0": np.zeros((copies.size, 0)) if rows.hidden0 is None else rows.hidden0[copies],
            "won": won,
            "copies": copies,
        }

    def _restart(self, rows: _Rows, copies: np.ndarray, new_episode: bool) -> None:
        """Rows ``copies`` start again at the copies' current step: a new episode, or the next piece of one."""
        obs, state, avail = rows.current
        for name in ("obs", "state", "avail", "actions", "reward", "terminated"):
            getattr(rows, name)[copies] = 0
        rows.obs[copies, 0], rows.state[copies, 0], rows.avail[copies, 0] = obs[copies], state[copies], avail[copies]
        rows.t[copies] = 0
        rows.fresh[copies] = new_episode
        if new_episode:
            rows.earlier[copies], rows.episode_steps[copies] = 0, 0
            if rows.hidden is not None:
                rows.hidden[copies] = 0
        if rows.hidden0 is not None:
            rows.hidden0[copies] = rows.hidden[copies]

    def _episodes(self, out: list[dict[str, np.ndarray]]) -> Episodes:
        parts = {key: np.concatenate([o[key] for o in out]) for key in out[0]}
        lengths = parts["lengths"]
        t_max = int(lengths.max())
        filled = np.arange(t_max)[None, :] < lengths[:, None]
        batch = EpisodeBatch(
            parts["obs"][:, : t_max + 1],
            parts["state"][:, : t_max + 1],
            parts["avail"][:, : t_max + 1],
            parts["actions"][:, :t_max],
            parts["reward"][:, :t_max],
            parts["terminated"][:, :t_max],
            filled,
        )
        won = parts["won"]
        infos = [{} if np.isnan(w) else {"battle_won": bool(w)} for w in won.tolist()]
        episodes = Episodes(batch, lengths, infos, self.reward_scalarisation, copies=parts["copies"])
        whole = parts["finished"].all() and parts["fresh"].all()
        if not whole:
            episodes.finished, episodes.earlier_returns = parts["finished"], parts["earlier"]
            if self.use_rnn:
                episodes.initial_hidden = parts["hidden0"]
        return episodes

    def __repr__(self) -> str:
        where = "between episodes" if self._rows is None else "with open rows"
        return f"EpisodeRunner({self.env.n_envs} envs, {where})"

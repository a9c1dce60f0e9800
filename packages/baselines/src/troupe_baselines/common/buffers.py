"""The episode replay buffer: ``[episode, time, agent, ...]`` arrays, stored compactly.

Observations and states are kept as ``int8``/``uint8`` while every value stored
so far is an integer in that range (LBF and RWARE observations are), and the
whole buffer switches to ``float32`` the first time one is not, so storage is
always exact.  Action masks are bit-packed, actions stored as ``uint8``.
Episodes are padded to ``episode_limit`` with ``filled`` marking real steps.

The arrays hold as many episode rows as have been needed so far, doubling up
to ``capacity`` (from ``_FIRST_ROWS``), rather than ``capacity`` rows from the
start: a full-capacity array is virtual memory only until written, but one
larger than the machine's memory is refused outright (MADDPG's 50,000
episodes of SMAC-lite 3s5z would be 29 GiB of observations), and a checkpoint
writes the rows held, not the empty ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_FIRST_ROWS = 64  # episode rows held at first; doubled when full, up to the capacity
BUFFER_ARRAYS = (  # what a checkpoint saves
    "obs",
    "state",
    "avail",
    "actions",
    "reward",
    "terminated",
    "filled",
    "episode_ids",
)


@dataclass
class EpisodeBatch:
    """A sample of episodes as numpy arrays (``obs`` etc. have ``T + 1`` time steps)."""

    obs: np.ndarray  # [B, T+1, N, D] float32
    state: np.ndarray  # [B, T+1, S] float32
    avail: np.ndarray  # [B, T+1, N, A] bool
    actions: np.ndarray  # [B, T, N] int64
    reward: np.ndarray  # [B, T, N] float32, each agent's own reward
    terminated: np.ndarray  # [B, T] bool
    filled: np.ndarray  # [B, T] bool
    index: np.ndarray | None = None  # [B] the buffer slots sampled (None for collected episodes)
    episode_ids: np.ndarray | None = None  # [B] the ids of the episodes in those slots


def _dtype_for(lo: float, hi: float, integral: bool) -> np.dtype:
    """The smallest exact dtype for values in ``[lo, hi]``."""
    if integral and lo >= 0 and hi <= 255:
        return np.dtype(np.uint8)
    if integral and lo >= -128 and hi <= 127:
        return np.dtype(np.int8)
    return np.dtype(np.float32)


class EpisodeReplayBuffer:
    """A ring buffer of ``capacity`` episodes."""

    def __init__(self, capacity: int, episode_limit: int, n_agents: int, obs_dim: int, state_dim: int, n_actions: int):
        if capacity < 1:
            raise ValueError(f"buffer capacity must be >= 1 episode, got {capacity}")
        self.capacity, self.limit = capacity, episode_limit
        T, rows = episode_limit, min(capacity, _FIRST_ROWS)
        self.obs = np.zeros((rows, T + 1, n_agents, obs_dim), np.uint8)
        self.state = np.zeros((rows, T + 1, state_dim), np.uint8)
        self.n_actions = n_actions
        self.avail = np.zeros((rows, T + 1, n_agents, (n_actions + 7) // 8), np.uint8)  # bit-packed masks
        self.actions = np.zeros((rows, T, n_agents), np.uint8 if n_actions <= 256 else np.int64)
        self.reward = np.zeros((rows, T, n_agents), np.float32)
        self.terminated = np.zeros((rows, T), bool)
        self.filled = np.zeros((rows, T), bool)
        self.episode_ids = np.full(rows, -1, np.int64)  # the n-th episode ever added has id n
        self.n_added = 0
        self.pos = 0
        self.size = 0
        self._ranges = {"obs": [0.0, 0.0, True], "state": [0.0, 0.0, True]}  # min, max, all integers so far

    def _store(self, name: str, index: int, values: np.ndarray) -> None:
        seen = self._ranges[name]
        if values.size:
            seen[0], seen[1] = min(seen[0], float(values.min())), max(seen[1], float(values.max()))
            seen[2] = seen[2] and bool(np.array_equal(values, np.round(values)))
        wanted = _dtype_for(*seen)
        current = getattr(self, name)
        if wanted != current.dtype:  # every stored value fits the new dtype exactly
            wider = np.zeros(current.shape, wanted)  # untouched pages cost nothing: copy the stored rows only
            wider[: self.size] = current[: self.size]
            current = wider
            setattr(self, name, current)
        current[index, : values.shape[0]] = values

    @property
    def rows(self) -> int:
        """Episode rows held now (at most ``capacity``)."""
        return len(self.episode_ids)

    def _grow(self) -> None:
        rows = min(self.capacity, 2 * self.rows)
        for name in BUFFER_ARRAYS:
            old = getattr(self, name)
            new = np.full((rows, *old.shape[1:]), -1 if name == "episode_ids" else 0, old.dtype)
            new[: len(old)] = old
            setattr(self, name, new)

    def add(self, obs, state, avail, actions, reward, terminated) -> None:
        """Add one episode: ``obs``/``state``/``avail`` have ``t + 1`` steps, the others ``t``."""
        t = actions.shape[0]
        if t > self.limit:
            raise ValueError(f"episode of {t} steps is longer than the buffer's episode limit {self.limit}")
        i = self.pos
        if i == self.rows:
            self._grow()
        for name in ("obs", "state", "avail", "actions", "reward", "terminated", "filled"):
            getattr(self, name)[i] = 0
        self._store("obs", i, obs)
        self._store("state", i, state)
        self.avail[i, : t + 1] = np.packbits(np.asarray(avail, dtype=bool), axis=-1)
        self.actions[i, :t] = actions
        self.reward[i, :t] = reward
        self.terminated[i, :t] = terminated
        self.filled[i, :t] = True
        self.episode_ids[i] = self.n_added
        self.n_added += 1
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def add_episodes(self, batch: EpisodeBatch, lengths: np.ndarray) -> None:
        """Add every episode of a collected batch, each trimmed to its length."""
        for e, t in enumerate(lengths):
            self.add(
                batch.obs[e, : t + 1],
                batch.state[e, : t + 1],
                batch.avail[e, : t + 1],
                batch.actions[e, :t],
                batch.reward[e, :t],
                batch.terminated[e, :t],
            )

    def can_sample(self, batch_size: int) -> bool:
        return self.size >= batch_size

    def sample(self, batch_size: int, rng: np.random.Generator) -> EpisodeBatch:
        idx = rng.choice(self.size, size=batch_size, replace=False)
        t = int(self.filled[idx].sum(axis=1).max())  # trim to the longest sampled episode
        return EpisodeBatch(
            obs=self.obs[idx, : t + 1].astype(np.float32),
            state=self.state[idx, : t + 1].astype(np.float32),
            avail=np.unpackbits(self.avail[idx, : t + 1], axis=-1, count=self.n_actions).astype(bool),
            actions=self.actions[idx, :t].astype(np.int64),
            reward=self.reward[idx, :t],
            terminated=self.terminated[idx, :t],
            filled=self.filled[idx, :t],
            index=idx,
            episode_ids=self.episode_ids[idx],
        )

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, n).nbytes for n in BUFFER_ARRAYS)

    @staticmethod
    def widest_episode_bytes(episode_limit: int, n_agents: int, obs_dim: int, state_dim: int, n_actions: int) -> int:
        """One episode row once observations and states are float32 (the most it takes): masks bit-packed,
        actions ``uint8``, rewards ``float32``, the two flags and the id."""
        steps = episode_limit
        observed = 4 * (steps + 1) * (n_agents * obs_dim + state_dim) + (steps + 1) * n_agents * -(-n_actions // 8)
        return observed + steps * (5 * n_agents + 2) + 8

    def bytes_per_episode(self) -> float:
        return self.nbytes / self.rows

    def float32_bytes_per_episode(self) -> float:
        """What one episode would take with every array stored as float32 (the usual layout)."""
        sizes = [getattr(self, n)[0].size for n in ("obs", "state", "actions", "reward", "terminated", "filled")]
        return 4.0 * (sum(sizes) + self.avail[0, ..., 0].size * self.n_actions)

    def __repr__(self) -> str:
        return (
            f"EpisodeReplayBuffer({self.size}/{self.capacity} episodes, obs {self.obs.dtype}, "
            f"{self.nbytes / 2**20:.1f} MiB, "
            f"{self.bytes_per_episode() / self.float32_bytes_per_episode():.0%} of float32)"
        )

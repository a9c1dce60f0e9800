"""The off-policy family: episodes go into a replay buffer, and updates follow the episodes stored.

As EPyMARL's episode runner: every collection runs (at least) one episode per
env copy, stores them whole, and once the buffer holds ``batch_size`` episodes
trains once per ``train_every`` episodes stored, on a sampled batch each time.
Subclasses (the value-based learners, MADDPG) define the networks,
``_policy_step`` and ``train``; ``_target_values`` gives them the target
networks' outputs for a batch through a :class:`TargetCache` when target
updates are hard copies.  Checkpoints carry the buffer and the cache, so a
resumed run continues exactly.
"""

from __future__ import annotations

import dataclasses
import io
import json
from collections.abc import Callable, Mapping
from typing import ClassVar

import numpy as np
import torch as th

from troupe_baselines.common.base_class import MultiAgentAlgorithm
from troupe_baselines.common.buffers import BUFFER_ARRAYS, EpisodeBatch, EpisodeReplayBuffer
from troupe_baselines.common.config import AlgorithmConfig, hyperparameter
from troupe_baselines.common.records import Episodes
from troupe_baselines.common.target_cache import TargetCache
from troupe_baselines.common.utils import npz_bytes


@dataclasses.dataclass
class OffPolicyConfig(AlgorithmConfig):
    """Replay and target-network hyperparameters (EPyMARL's names); buffer and batch sizes count episodes."""

    buffer_size: int = hyperparameter(5000, ge=1)
    batch_size: int = hyperparameter(32, ge=1)
    # > 1: hard copy every that many updates; <= 1: Polyak tau (0 would never update the targets)
    target_update_interval: float = hyperparameter(200, gt=0)
    # memory for reusing target values between hard updates (0: off)
    target_cache_mib: float = hyperparameter(256.0, ge=0)
    # episodes collected per update (EPyMARL: 1; the paper's MADDPG: every 100 steps)
    train_every: int = hyperparameter(1, ge=1)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.batch_size > self.buffer_size:
            raise ValueError(
                f"{type(self).__name__}.batch_size ({self.batch_size}) must be at most buffer_size "
                f"({self.buffer_size}): the buffer must hold a batch of episodes before training starts"
            )


class OffPolicyAlgorithm(MultiAgentAlgorithm):
    """Base class of the replay-buffer algorithms."""

    config_class = OffPolicyConfig
    target_cache: TargetCache | None = None  # set by ``_build`` through ``_make_target_cache``
    _resume_files: ClassVar[tuple[str, ...]] = ("buffer.npz", "buffer.json", "target_cache.npz")

    def _make_buffer(self) -> EpisodeReplayBuffer:
        s = self.spaces
        return EpisodeReplayBuffer(
            self.config.buffer_size, s.episode_limit, self.n_agents, s.obs_dim, s.state_dim, s.n_actions
        )

    def _learn_step(self) -> Episodes:
        """One collection, then one update per ``train_every`` episodes it brought (as many as a collection of
        one episode at a time would have made, however many copies the env has)."""
        episodes = self._collect("explore")
        self.buffer.add_episodes(episodes.batch, episodes.lengths)
        every = self.config.train_every
        due = (self.n_episodes + len(episodes.lengths)) // every - self.n_episodes // every
        for _ in range(due if self.buffer.can_sample(self.config.batch_size) else 0):
            self.logger.record("train/loss", self.train())
        return episodes

    def train(self) -> float:
        """One update on a batch sampled from the buffer; returns the loss."""
        raise NotImplementedError

    # ------------------------------------------------------ target values
    @property
    def _target_version(self) -> int:
        """How many hard target copies have happened (the target networks change with it)."""
        return self.n_updates // int(self.config.target_update_interval)

    def _make_target_cache(self, shape: tuple[int, ...]) -> TargetCache | None:
        """A cache of per-step target values of ``shape``, when target updates are hard copies."""
        c = self.config
        if c.target_update_interval <= 1 or c.target_cache_mib <= 0:
            return None
        cache = TargetCache(c.buffer_size, self.spaces.episode_limit, shape, c.target_cache_mib * 2**20)
        return cache if cache.enabled else None

    def _target_values(
        self, batch: EpisodeBatch, steps: int, compute: Callable[[np.ndarray | slice], th.Tensor]
    ) -> th.Tensor:
        """``compute(rows)``: the target networks' values ``[rows, steps, ...]`` for rows of ``batch``, cached."""
        if self.target_cache is None:
            return compute(slice(None))
        values = self.target_cache.fetch(batch.index, batch.episode_ids, self._target_version, steps, compute)
        return values.to(self.device)

    def set_parameters(self, parameters: Mapping[str, Mapping[str, th.Tensor]], exact_match: bool = True) -> None:
        super().set_parameters(parameters, exact_match)
        if self.target_cache is not None:
            self.target_cache.clear()  # the target networks may have changed

    def _log_extra(self) -> None:
        if self.target_cache is not None:
            self.logger.record("train/target_cache_hit_rate", self.target_cache.hit_rate)

    # ------------------------------------------------------------ resuming
    def _resume_extras(self) -> dict[str, bytes]:
        b = self.buffer
        state = {"pos": b.pos, "size": b.size, "ranges": b._ranges, "n_added": b.n_added}
        cache = self.target_cache
        return {
            "buffer.npz": npz_bytes({n: getattr(b, n) for n in BUFFER_ARRAYS}),
            "buffer.json": json.dumps(state).encode(),
            "target_cache.npz": b"" if cache is None else cache.state_bytes(self._target_version),
        }

    def _restore_extras(self, extras: dict[str, bytes]) -> None:
        state = json.loads(extras["buffer.json"])
        with np.load(io.BytesIO(extras["buffer.npz"]), allow_pickle=False) as arrays:
            for name in BUFFER_ARRAYS:
                setattr(self.buffer, name, arrays[name].copy())
        b = self.buffer
        b.pos, b.size, b._ranges, b.n_added = state["pos"], state["size"], state["ranges"], state["n_added"]
        if self.target_cache is not None and extras["target_cache.npz"]:
            self.target_cache.load_state_bytes(extras["target_cache.npz"])

"""The off-policy family: episodes go into a replay buffer and each collection is followed by one update.

As EPyMARL's episode runner: every collection runs one episode per env, stores
them whole, and once the buffer holds ``batch_size`` episodes trains once on a
sampled batch.  Subclasses (the value-based learners, MADDPG) define the
networks, ``_policy_step`` and ``train``.  Checkpoints carry the buffer, so a
resumed run continues exactly.
"""

from __future__ import annotations

import io
import json
from typing import ClassVar

import numpy as np

from troupe_baselines.common.base_class import Episodes, MultiAgentAlgorithm, buffer_bytes
from troupe_baselines.common.buffers import EpisodeReplayBuffer

BUFFER_ARRAYS = ("obs", "state", "avail", "actions", "reward", "terminated", "filled")


class OffPolicyAlgorithm(MultiAgentAlgorithm):
    """Base class of the replay-buffer algorithms; ``config`` needs ``buffer_size`` and ``batch_size``."""

    _resume_files: ClassVar[tuple[str, ...]] = ("buffer.npz", "buffer.json")

    def _make_buffer(self) -> EpisodeReplayBuffer:
        s = self.spaces
        return EpisodeReplayBuffer(
            self.config.buffer_size, s.episode_limit, self.n_agents, s.obs_dim, s.state_dim, s.n_actions
        )

    def _learn_step(self) -> Episodes:
        episodes = self._collect("explore")
        self.buffer.add_episodes(episodes.batch, episodes.lengths)
        if self.buffer.can_sample(self.config.batch_size):
            self.logger.record("train/loss", self.train())
        return episodes

    def train(self) -> float:
        """One update on a batch sampled from the buffer; returns the loss."""
        raise NotImplementedError

    def _resume_extras(self) -> dict[str, bytes]:
        b = self.buffer
        state = {"pos": b.pos, "size": b.size, "ranges": b._ranges}
        return {
            "buffer.npz": buffer_bytes({n: getattr(b, n) for n in BUFFER_ARRAYS}),
            "buffer.json": json.dumps(state).encode(),
        }

    def _restore_extras(self, extras: dict[str, bytes]) -> None:
        state = json.loads(extras["buffer.json"])
        with np.load(io.BytesIO(extras["buffer.npz"]), allow_pickle=False) as arrays:
            for name in BUFFER_ARRAYS:
                setattr(self.buffer, name, arrays[name].copy())
        self.buffer.pos, self.buffer.size, self.buffer._ranges = state["pos"], state["size"], state["ranges"]

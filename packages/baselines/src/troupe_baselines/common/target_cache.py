"""Target-network outputs per replay-buffer episode, reused while the target network stays the same.

With hard target updates (``target_update_interval > 1``) the target networks
are fixed for that many updates, and the sampler draws many of the buffer's
episodes more than once in that time: early in training, while the buffer
holds a few hundred episodes, almost every episode of a batch was already in
an earlier one; with EPyMARL's 5000 episodes and 200 updates of 32, about 45 % (measured).
Their target values are then a lookup instead of a recurrent forward pass.

The cache is direct-mapped: buffer slot ``i`` lives in cache slot
``i % n_slots``, tagged with the id of the episode stored there and the
target version it was computed for, so an overwritten episode or a newer
target network never hits.  Its size is bounded by ``max_bytes``.
"""

from __future__ import annotations

import io
from collections.abc import Callable

import numpy as np
import torch as th


class TargetCache:
    """Values ``[steps, *shape]`` (float32) per episode for up to ``capacity`` buffer slots."""

    def __init__(self, capacity: int, steps: int, shape: tuple[int, ...], max_bytes: float):
        per_episode = 4 * steps * int(np.prod(shape, dtype=np.int64))
        self.n_slots = int(min(capacity, max_bytes // max(per_episode, 1)))
        self.values = np.zeros((self.n_slots, steps, *shape), np.float32)  # pages are only touched when written
        self.tags = np.full(self.n_slots, -1, np.int64)  # id of the episode each slot holds
        self.versions = np.full(self.n_slots, -1, np.int64)  # the target version it was computed for
        self.lookups = self.hits = 0

    @property
    def enabled(self) -> bool:
        return self.n_slots > 0

    def fetch(
        self,
        index: np.ndarray,
        episode_ids: np.ndarray,
        version: int,
        steps: int,
        compute: Callable[[np.ndarray], th.Tensor],
    ) -> th.Tensor:
        """The values of buffer slots ``index`` (``[B, steps, *shape]``); ``compute(rows)`` fills the misses.

        ``compute`` gets the rows of the batch to evaluate and returns their
        values as a ``[len(rows), steps, *shape]`` tensor.
        """
        slots = index % self.n_slots
        hit = (self.tags[slots] == episode_ids) & (self.versions[slots] == version)
        self.lookups += hit.size
        self.hits += int(hit.sum())
        out = np.empty((index.size, steps, *self.values.shape[2:]), np.float32)
        out[hit] = self.values[slots[hit], :steps]
        rows = np.flatnonzero(~hit)
        if rows.size:
            computed = compute(rows).detach().cpu().numpy()
            out[rows] = computed
            self.values[slots[rows], :steps] = computed
            self.tags[slots[rows]], self.versions[slots[rows]] = episode_ids[rows], version
        return th.from_numpy(out)

    def clear(self) -> None:
        """Forget everything (the target networks changed outside a scheduled update)."""
        self.tags[:] = -1
        self.versions[:] = -1

    @property
    def hit_rate(self) -> float:
        return self.hits / self.lookups if self.lookups else 0.0

    # ------------------------------------------------------------ resuming
    def state_bytes(self, version: int) -> bytes:
        """The slots valid for ``version`` as an ``.npz`` blob (the rest could never hit again)."""
        live = np.flatnonzero(self.versions == version)
        out = io.BytesIO()
        counts = np.array([self.lookups, self.hits], np.int64)  # the logged hit rate goes on where it was
        np.savez(
            out, slots=live, tags=self.tags[live], versions=self.versions[live], values=self.values[live], counts=counts
        )
        return out.getvalue()

    def load_state_bytes(self, blob: bytes) -> None:
        self.clear()
        with np.load(io.BytesIO(blob), allow_pickle=False) as saved:
            slots = saved["slots"]
            if slots.size and (slots.max() >= self.n_slots or saved["values"].shape[1:] != self.values.shape[1:]):
                raise ValueError("the checkpoint's target cache does not fit this model's buffer")
            self.tags[slots], self.versions[slots] = saved["tags"], saved["versions"]
            self.values[slots] = saved["values"]
            if "counts" in saved:
                self.lookups, self.hits = (int(n) for n in saved["counts"])

    def __repr__(self) -> str:
        return f"TargetCache({self.n_slots} slots, {self.values.nbytes / 2**20:.1f} MiB, hit rate {self.hit_rate:.0%})"

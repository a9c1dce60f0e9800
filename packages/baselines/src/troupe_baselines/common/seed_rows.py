"""A seed group's data: each run's rows out of one collection, and the runs' rows back as one seed-major batch.

The stacked networks (:mod:`~troupe_baselines.common.stacking`) take a batch
whose first axis holds the runs' rows one run after the other, the same
number for each.  :func:`split_by_run` cuts a collection of every copy (run
``s`` plays copies ``s * E .. (s + 1) * E - 1``) into each run's episodes;
:func:`seed_major` puts the runs' rows back together, padding each run to the
same number of rows and steps with empty rows (``filled`` false, so every
masked sum leaves them out); :class:`RunBuffers` samples each run's replay
buffer with that run's generator and joins the samples so; :class:`RunLoggers`
passes a value logged by the stacked twin to each run's logger, element ``s``
of a per-run array to run ``s``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from troupe_baselines.common.buffers import EpisodeBatch
from troupe_baselines.common.records import Episodes

_FIELDS = ("obs", "state", "avail", "actions", "reward", "terminated", "filled")


def _batch_rows(batch: EpisodeBatch, rows: np.ndarray) -> EpisodeBatch:
    return EpisodeBatch(*(getattr(batch, name)[rows] for name in _FIELDS))


def split_by_run(episodes: Episodes, n_runs: int, copies_per_run: int) -> list[Episodes]:
    """Each run's rows of one collection of all the group's copies (``episodes.copies`` says whose)."""
    run_of_row = episodes.copies // copies_per_run
    out = []
    for s in range(n_runs):
        rows = np.flatnonzero(run_of_row == s)

        def take(a: np.ndarray | None, rows: np.ndarray = rows) -> np.ndarray | None:
            return None if a is None else a[rows]

        out.append(
            Episodes(
                _batch_rows(episodes.batch, rows),
                episodes.lengths[rows],
                [episodes.infos[r] for r in rows.tolist()],
                episodes.reward_scalarisation,
                finished=take(episodes.finished),
                earlier_returns=take(episodes.earlier_returns),
                initial_hidden=take(episodes.initial_hidden),
                copies=episodes.copies[rows] - s * copies_per_run,
            )
        )
    return out


def _padded(a: np.ndarray, rows: int, steps: int | None) -> np.ndarray:
    """``a`` with zero rows appended to ``rows`` (and zero steps to ``steps`` on axis 1)."""
    widths = [(0, rows - a.shape[0])] + [(0, 0)] * (a.ndim - 1)
    if steps is not None:
        widths[1] = (0, steps - a.shape[1])
    return np.pad(a, widths)


def seed_major_batch(batches: Sequence[EpisodeBatch], rows: int | None = None) -> EpisodeBatch:
    """The runs' batches as one, run after run, each padded to ``rows`` rows and to the longest's steps."""
    rows = max(b.actions.shape[0] for b in batches) if rows is None else rows
    steps = max(b.actions.shape[1] for b in batches)
    parts = {
        name: np.concatenate(
            [_padded(getattr(b, name), rows, steps + (1 if name in ("obs", "state", "avail") else 0)) for b in batches]
        )
        for name in _FIELDS
    }
    return EpisodeBatch(**parts)


def seed_major(parts: Sequence[Episodes]) -> Episodes:
    """The runs' collections as one seed-major :class:`Episodes` for the stacked twin's update."""
    rows = max(len(p.lengths) for p in parts)
    batch = seed_major_batch([p.batch for p in parts], rows)
    lengths = np.concatenate([_padded(p.lengths, rows, None) for p in parts])
    episodes = Episodes(batch, lengths, [], parts[0].reward_scalarisation)
    if any(p.finished is not None for p in parts):  # pieces: every run's rows say where they stand

        def column(p: Episodes, value: np.ndarray | None, default: Any) -> np.ndarray:
            return _padded(default(len(p.lengths)) if value is None else value, rows, None)

        episodes.finished = np.concatenate([column(p, p.finished, lambda n: np.ones(n, bool)) for p in parts])
        episodes.earlier_returns = np.concatenate([column(p, p.earlier_returns, np.zeros) for p in parts])
        shapes = [p.initial_hidden.shape[1:] for p in parts if p.initial_hidden is not None]
        if shapes:
            zeros = lambda n: np.zeros((n, *shapes[0]), np.float32)  # noqa: E731
            episodes.initial_hidden = np.concatenate([column(p, p.initial_hidden, zeros) for p in parts])
    return episodes


class RunBuffers:
    """The runs' replay buffers as the stacked twin's one: each sampled with its run's own generator."""

    def __init__(self, runs: Sequence[Any]) -> None:
        self.runs = list(runs)

    def can_sample(self, batch_size: int) -> bool:
        return all(run.buffer.can_sample(batch_size) for run in self.runs)

    def sample(self, batch_size: int, rng: Any = None) -> EpisodeBatch:
        """``batch_size`` episodes of every run, seed-major (``rng`` is unused: each run draws with its own)."""
        return seed_major_batch([run.buffer.sample(batch_size, run.rng) for run in self.runs])


class RunLoggers:
    """The stacked twin's logger: a value for every run's logger, or per-run values ``[S]`` one each."""

    def __init__(self, runs: Sequence[Any]) -> None:
        self.runs = list(runs)

    def record(self, key: str, value: Any, exclude: Any = None) -> None:
        if isinstance(value, np.ndarray) and value.shape == (len(self.runs),):
            for run, v in zip(self.runs, value.tolist()):
                run.logger.record(key, v, exclude)
        else:
            for run in self.runs:
                run.logger.record(key, value, exclude)

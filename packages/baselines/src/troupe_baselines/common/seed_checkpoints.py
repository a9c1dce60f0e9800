"""What a seed group's checkpoints need: each run's seat in the group, and the one set of checkpoints to resume.

A run of a :class:`~troupe_baselines.seed_group.SeedGroup` has a :class:`Seat`
for its ``runner``: a checkpoint of the run (the ordinary
:func:`~troupe_baselines.common.save_util.save_checkpoint`) ends the group's
episodes in progress, saves the generators of the run's copies of the
group's envs and the run's place in the group (seeds, index, owed updates,
the group's collection).  The group writes every run's checkpoint at one
collection; :func:`consistent_checkpoints` picks the newest collection that
every run has a checkpoint of.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from troupe_baselines.common.save_util import load_model

LAST, PREVIOUS = "last.zip", "previous.zip"  # a run's newest checkpoint, and the one before


class Seat:
    """A group's run's ``runner``: what its checkpoints need of the group (its copies' generators, its place)."""

    def __init__(self, group: Any, index: int) -> None:
        self.group, self.index = group, index
        self.env = RunCopies(group, index)

    def end_episodes(self) -> None:  # a checkpoint ends the episodes in progress: the whole group's
        self.group.runner.end_episodes()

    def group_state(self) -> dict[str, Any]:
        g = self.group
        return {"seeds": g.seeds, "index": self.index, "owed": int(g._owed[self.index]), "collections": g._collections}

    def run(self, *args: Any, **kwargs: Any) -> None:
        raise RuntimeError("this run trains in a seed group: call the group's learn(), or load its checkpoint alone")


class RunCopies:
    """Run ``index``'s copies of the group's envs, as far as a checkpoint asks: their generators' states."""

    def __init__(self, group: Any, index: int) -> None:
        self.group, self.index = group, index
        self.n_envs = group.per_run

    def _slice(self) -> slice:
        return slice(self.index * self.n_envs, (self.index + 1) * self.n_envs)

    def rng_states(self) -> list | None:
        states = self.group.runner.env.rng_states()
        return None if states is None else states[self._slice()]


def consistent_checkpoints(checkpoint_dirs: Sequence[Path]) -> list[Path] | None:
    """Each run's checkpoint of one group collection: ``last.zip``, or ``previous.zip`` where a stop came
    while the runs' files were written; ``None`` if the runs have none in common."""
    options: list[dict[int, Path]] = []
    for folder in checkpoint_dirs:
        found = {}
        for name in (PREVIOUS, LAST):
            path = Path(folder) / name
            if path.exists():
                _, _, _, extras = load_model(path, extra=("resume.json",))
                place = json.loads(extras["resume.json"]).get("seed_group")
                if place is not None:
                    found[place["collections"]] = path
        options.append(found)
    common = set.intersection(*(set(o) for o in options)) if options else set()
    if not common:
        return None
    k = max(common)
    return [o[k] for o in options]

"""The data model: a run is one (algorithm, task, seed, config) with named curves.

A :class:`Curve` maps evaluation steps to values.  A :class:`Run` holds one
or more named curves (``"return"`` is the evaluation return, ``"win_rate"``
the win rate where a task reports one) and, optionally, the per-episode
evaluation returns at each evaluation.  A :class:`RunSet` is a list of runs
that can be filtered and grouped by any of the keys.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, overload

import numpy as np

KEYS = ("algorithm", "task", "seed", "config_id", "env")


@dataclass(frozen=True)
class Curve:
    """Values at increasing evaluation steps (``float64`` arrays of one length)."""

    steps: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        steps = np.asarray(self.steps, dtype=np.float64).reshape(-1)
        values = np.asarray(self.values, dtype=np.float64).reshape(-1)
        if steps.shape != values.shape:
            raise ValueError(f"a curve needs as many steps as values, got {steps.size} and {values.size}")
        if steps.size > 1 and np.any(np.diff(steps) <= 0):
            raise ValueError("curve steps must be strictly increasing; build it with Curve.from_log(...)")
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "values", values)

    @classmethod
    def from_log(cls, steps: Sequence[float], values: Sequence[float]) -> Curve:
        """A curve from logged points in file order, restarts included.

        Where the step goes back (a resumed run), the earlier points at or
        after the restart step are discarded, as rl-reliability-metrics does;
        the result is sorted by step.
        """
        steps = np.asarray(steps, dtype=np.float64).reshape(-1)
        values = np.asarray(values, dtype=np.float64).reshape(-1)
        if steps.shape != values.shape:
            raise ValueError(f"a curve needs as many steps as values, got {steps.size} and {values.size}")
        keep = np.ones(steps.size, bool)
        for i in np.flatnonzero(np.diff(steps) <= 0) + 1:
            keep[:i] &= steps[:i] < steps[i]
        steps, values = steps[keep], values[keep]
        order = np.argsort(steps, kind="stable")
        return cls(steps[order], values[order])

    def __len__(self) -> int:
        return int(self.steps.size)

    def as_array(self) -> np.ndarray:
        """The ``2 x n`` layout of rl-reliability-metrics (row 0 steps, row 1 values)."""
        return np.stack([self.steps, self.values])

    def __repr__(self) -> str:
        if not len(self):
            return "Curve(empty)"
        return f"Curve({len(self)} points, steps {self.steps[0]:g}..{self.steps[-1]:g})"


@dataclass(frozen=True)
class EpisodeReturns:
    """Per-episode evaluation returns: ``returns[k]`` were collected at ``steps[k]``."""

    steps: np.ndarray
    returns: tuple[np.ndarray, ...]

    def __post_init__(self) -> None:
        steps = np.asarray(self.steps, dtype=np.float64).reshape(-1)
        returns = tuple(np.asarray(r, dtype=np.float64).reshape(-1) for r in self.returns)
        if len(returns) != steps.size:
            raise ValueError(f"{steps.size} evaluation steps but {len(returns)} sets of episode returns")
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "returns", returns)

    def at(self, step: float) -> np.ndarray | None:
        hits = np.flatnonzero(self.steps == step)
        return self.returns[hits[0]] if hits.size else None


def config_id(config: Mapping[str, Any]) -> str:
    """A short stable id of a hyperparameter configuration (seed and paths excluded)."""
    ignore = {"seed", "local_results_path", "checkpoint_path", "label", "unique_token", "repeat_id"}
    cleaned = {k: v for k, v in config.items() if k not in ignore}
    text = json.dumps(cleaned, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:8]


@dataclass
class Run:
    """One training run."""

    algorithm: str
    task: str
    seed: int | str
    curves: dict[str, Curve]
    config: dict[str, Any] = field(default_factory=dict)
    episodes: dict[str, EpisodeReturns] = field(default_factory=dict)
    absolute: dict[str, np.ndarray] = field(default_factory=dict)  # e.g. marl-eval's absolute_metrics
    env: str = ""
    source: str = ""
    config_id: str = ""
    guessed: tuple[str, ...] = ()  # what the reader inferred rather than read, e.g. "algorithm 'x' (the folder name)"

    def __post_init__(self) -> None:
        if not self.config_id:
            self.config_id = config_id(self.config)
        if not self.env:
            self.env = env_of(self.task)

    def curve(self, metric: str) -> Curve:
        try:
            return self.curves[metric]
        except KeyError:
            raise KeyError(
                f"run {self.algorithm}/{self.task}/seed {self.seed} ({self.source or 'no file'}) has no curve "
                f"{metric!r}; it has {sorted(self.curves)}"
            ) from None

    def key(self, name: str) -> Any:
        if name not in KEYS:
            raise ValueError(f"unknown run key {name!r}; keys are {KEYS}")
        return getattr(self, name)

    def __repr__(self) -> str:
        return (
            f"Run({self.algorithm!r}, {self.task!r}, seed={self.seed!r}, config={self.config_id}, "
            f"curves={sorted(self.curves)})"
        )


def env_of(task: str) -> str:
    """The environment family of a task id: ``"lbf/8x8-2p-3f-v0"`` -> ``"lbf"``.

    Ids of other tools are recognised too (``lbforaging:Foraging-...`` -> ``lbf``,
    ``rware-tiny-2ag-v2`` -> ``rware``, ``simple_spread`` -> ``mpe``, SMAC maps -> ``smac``).
    """
    lowered = task.lower()
    if "/" in lowered:
        return lowered.split("/", 1)[0]
    for needle, family in (("foraging", "lbf"), ("rware", "rware"), ("simple_", "mpe"), ("mpe", "mpe")):
        if needle in lowered:
            return family
    if lowered.startswith(("sc2", "smac")) or lowered in SMAC_MAPS:
        return "smac"
    return lowered.split(":", 1)[0].split("-", 1)[0]


SMAC_MAPS = frozenset(
    "3m 8m 25m 5m_vs_6m 8m_vs_9m 10m_vs_11m 27m_vs_30m mmm mmm2 2s3z 3s5z 3s5z_vs_3s6z 3s_vs_3z 3s_vs_4z "
    "3s_vs_5z 1c3s5z 2m_vs_1z corridor 6h_vs_8z 2s_vs_1sc so_many_baneling bane_vs_bane 2c_vs_64zg".split()
)


class RunSet(Sequence[Run]):
    """An ordered collection of runs; filter and group by any run key."""

    def __init__(self, runs: Iterable[Run] = ()) -> None:
        self._runs = list(runs)

    @overload
    def __getitem__(self, index: int) -> Run: ...
    @overload
    def __getitem__(self, index: slice) -> RunSet: ...
    def __getitem__(self, index):
        if isinstance(index, slice):
            return RunSet(self._runs[index])
        return self._runs[index]

    def __len__(self) -> int:
        return len(self._runs)

    def __iter__(self) -> Iterator[Run]:
        return iter(self._runs)

    def __add__(self, other: Iterable[Run]) -> RunSet:
        return RunSet([*self._runs, *other])

    def filter(self, predicate: Callable[[Run], bool] | None = None, **criteria: Any) -> RunSet:
        """Runs whose keys equal ``criteria`` (a value or a collection of values) and satisfy ``predicate``."""
        for name in criteria:
            if name not in KEYS:
                raise ValueError(f"unknown run key {name!r}; keys are {KEYS}")

        def ok(run: Run) -> bool:
            for name, wanted in criteria.items():
                value = run.key(name)
                if isinstance(wanted, (list, tuple, set, frozenset)):
                    if value not in wanted:
                        return False
                elif value != wanted:
                    return False
            return predicate is None or predicate(run)

        return RunSet(r for r in self._runs if ok(r))

    def group_by(self, *keys: str) -> dict[Any, RunSet]:
        """``{key value (a tuple for several keys): runs}``, in first-seen order."""
        for name in keys:
            if name not in KEYS:
                raise ValueError(f"unknown run key {name!r}; keys are {KEYS}")
        groups: dict[Any, list[Run]] = {}
        for run in self._runs:
            value = tuple(run.key(k) for k in keys)
            groups.setdefault(value[0] if len(keys) == 1 else value, []).append(run)
        return {k: RunSet(v) for k, v in groups.items()}

    def unique(self, key: str) -> list[Any]:
        return list(self.group_by(key))

    @property
    def algorithms(self) -> list[str]:
        return self.unique("algorithm")

    @property
    def tasks(self) -> list[str]:
        return self.unique("task")

    def __repr__(self) -> str:
        return f"RunSet({len(self)} runs, algorithms={self.algorithms}, tasks={self.tasks})"

"""The paper's metrics (Papoudakis et al., section 4.2).

* **Maximum returns**: per (task, algorithm), the hyperparameter
  configuration and evaluation step with the highest mean return over seeds;
  reported as mean and standard deviation over seeds at that step.  Where a
  run has per-episode evaluation returns at that step, its value is their mean
  (the paper re-evaluated the saved models over 1000 episodes).
* **Average returns**: with the same best configuration, each seed's mean over
  all its evaluations; mean and standard deviation over seeds.
* **Normalised returns** per environment: each seed's average return,
  min-max normalised to [0, 1] per task over every algorithm and seed of the
  task, then mean and standard deviation per (environment, algorithm) over its
  tasks and seeds.
* **Win rate**: maximum returns of the ``win_rate`` curve.

Standard deviations are population ones (``ddof=0``), as numpy's default.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from troupe_metrics.align import align
from troupe_metrics.runs import Run, RunSet


@dataclass(frozen=True)
class Estimate:
    """A mean and standard deviation over seeds, with where it came from."""

    mean: float
    std: float
    values: tuple[float, ...]  # one per seed
    config_id: str = ""
    step: float | None = None
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.values)

    def __str__(self) -> str:
        return f"{self.mean:.2f} (n = 1)" if self.n == 1 else f"{self.mean:.2f} ± {self.std:.2f}"


def _estimate(values: np.ndarray, **info) -> Estimate:
    values = np.asarray(values, dtype=np.float64)
    return Estimate(float(values.mean()), float(values.std()), tuple(values.tolist()), **info)


def best_configuration(runs: RunSet, metric: str = "return") -> tuple[str, float, RunSet]:
    """``(config_id, step, runs of that config)`` with the highest mean over seeds of ``metric``."""
    best: tuple[float, str, float, RunSet] | None = None
    for cid, group in runs.group_by("config_id").items():
        grid, values = align([r.curve(metric) for r in group])
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a grid point no seed logged near: NaN, skipped below
            means = np.nanmean(values, axis=0) if values.size else np.array([])
        if not np.isfinite(means).any():
            continue
        k = int(np.nanargmax(means))
        if best is None or means[k] > best[0]:
            best = (float(means[k]), cid, float(grid[k]), group)
    if best is None:
        raise ValueError(f"no run of {runs.algorithms} on {runs.tasks} has a finite {metric!r} value")
    return best[1], best[2], best[3]


def _value_near(run: Run, metric: str, step: float) -> float:
    curve = run.curve(metric)
    k = int(np.argmin(np.abs(curve.steps - step)))
    episodes = run.episodes.get(metric)
    if episodes is not None:
        returns = episodes.at(curve.steps[k])
        if returns is not None and returns.size:
            return float(returns.mean())
    return float(curve.values[k])


def max_returns(runs: RunSet, metric: str = "return") -> dict[tuple[str, str], Estimate]:
    """``{(task, algorithm): Estimate}`` of the paper's maximum returns (Table 3)."""
    out = {}
    for (task, algorithm), group in runs.group_by("task", "algorithm").items():
        cid, step, best = best_configuration(group, metric)
        out[(task, algorithm)] = _estimate(
            np.array([_value_near(r, metric, step) for r in best]), config_id=cid, step=step
        )
    return out


def average_returns(
    runs: RunSet, metric: str = "return", select_by: str | None = None
) -> dict[tuple[str, str], Estimate]:
    """``{(task, algorithm): Estimate}`` of the paper's average returns (Table 4).

    The configuration is the one of :func:`max_returns` on ``select_by``
    (default: ``metric``).
    """
    out = {}
    for (task, algorithm), group in runs.group_by("task", "algorithm").items():
        cid, _, best = best_configuration(group, select_by or metric)
        out[(task, algorithm)] = _estimate(np.array([r.curve(metric).values.mean() for r in best]), config_id=cid)
    return out


def normalised_returns(runs: RunSet, metric: str = "return") -> dict[tuple[str, str], Estimate]:
    """``{(env, algorithm): Estimate}`` of average returns normalised to [0, 1] per task (Figure 1).

    A task where every value is equal normalises to 0.
    """
    averages = average_returns(runs, metric)
    pooled: dict[tuple[str, str], list[float]] = {}
    env_of = {run.task: run.env for run in runs}
    for task in sorted({t for t, _ in averages}):  # a fixed order: the pooled values' sums are the same every run
        algos = [a for t, a in averages if t == task]
        everything = np.concatenate([averages[(task, a)].values for a in algos])
        lo, hi = everything.min(), everything.max()
        for a in algos:
            values = np.asarray(averages[(task, a)].values)
            scaled = np.zeros_like(values) if hi == lo else (values - lo) / (hi - lo)
            pooled.setdefault((env_of[task], a), []).extend(scaled.tolist())
    return {key: _estimate(np.array(v)) for key, v in sorted(pooled.items())}


def win_rates(runs: RunSet) -> dict[tuple[str, str], Estimate]:
    """Maximum returns of the ``win_rate`` curve (the paper's SMAC rows)."""
    return max_returns(runs.filter(lambda r: "win_rate" in r.curves), "win_rate")

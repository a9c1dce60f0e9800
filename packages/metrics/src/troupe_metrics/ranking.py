"""Rankings of algorithms per task, with bootstrap intervals and permutation tests (Chan et al.).

Values come as ``{algorithm: {task: array}}``: per-run metrics (DT, SRT, LRT,
already collapsed over the eval points of a timeframe) give one value per
run, across-run metrics (DR, RR) one value per task.  For each task every
value of every algorithm is ranked together with ``scipy.stats.rankdata``
(ties share the average rank); rank 1 is the best, whichever way the metric
points.  An algorithm's mean rank is the mean over its values and the tasks.

Random results take a ``seed`` and repeat exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

Values = Mapping[str, Mapping[str, np.ndarray]]


def collapse(values: np.ndarray, eval_points: Sequence[float], n_timeframes: int = 1, timeframe: int = 0) -> np.ndarray:
    """The median over the eval points of one timeframe (the reference's ``get_timeframe_points``).

    Timeframes split ``[eval_points[0], eval_points[-1]]`` into equal lengths
    measured in absolute steps; the last takes the remainder.  ``values`` has
    eval points on its last axis.
    """
    points = np.asarray(eval_points, dtype=np.float64)
    length = (points[-1] - points[0]) / n_timeframes
    start = timeframe * length
    chosen = points >= start
    if timeframe < n_timeframes - 1:
        chosen &= points < (timeframe + 1) * length
    if not chosen.any():
        raise ValueError(f"timeframe {timeframe} of {n_timeframes} holds no eval point")
    return np.median(np.asarray(values, dtype=np.float64)[..., chosen], axis=-1)


def _tasks(values: Values) -> list[str]:
    tasks = None
    for algo, per_task in values.items():
        names = set(per_task)
        if tasks is None:
            tasks = names
        elif names != tasks:
            raise ValueError(f"{algo!r} has tasks {sorted(names)}, others have {sorted(tasks)}; rank on common tasks")
    return sorted(tasks or [])


def ranks(values: Values, bigger_is_better: bool) -> dict[str, dict[str, np.ndarray]]:
    """``{algorithm: {task: ranks of its values}}``, 1 = best."""
    algos = list(values)
    out: dict[str, dict[str, np.ndarray]] = {a: {} for a in algos}
    for task in _tasks(values):
        parts = [np.atleast_1d(np.asarray(values[a][task], dtype=np.float64)) for a in algos]
        flat = np.concatenate(parts)
        if np.isnan(flat).any():
            raise ValueError(f"task {task!r} holds NaN metric values; they cannot be ranked")
        r = stats.rankdata(flat)
        if bigger_is_better:
            r = flat.size + 1 - r
        offset = 0
        for a, part in zip(algos, parts):
            out[a][task] = r[offset : offset + part.size]
            offset += part.size
    return out


def mean_ranks(values: Values, bigger_is_better: bool) -> dict[str, float]:
    """Mean rank per algorithm over its values and all tasks."""
    r = ranks(values, bigger_is_better)
    return {a: float(np.mean(np.concatenate(list(per_task.values())))) for a, per_task in r.items()}


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def sample_ranks(fixed: np.ndarray, samples: np.ndarray, bigger_is_better: bool) -> np.ndarray:
    """Ranks of each row of ``samples`` among ``fixed`` plus that row; shape of ``samples``."""
    n = samples.shape[0]
    combined = np.concatenate([np.broadcast_to(fixed, (n, fixed.size)), samples], axis=1)
    r = stats.rankdata(combined, axis=1)
    if bigger_is_better:
        r = combined.shape[1] + 1 - r
    return r[:, fixed.size :]


def bootstrap_mean_rank(
    values: Values,
    algorithm: str,
    bigger_is_better: bool,
    n_samples: int = 1000,
    alpha: float = 0.05,
    seed: int | np.random.Generator | None = 0,
    resampled: Mapping[str, np.ndarray] | None = None,
) -> np.ndarray:
    """``[lower, upper]`` percentile interval of ``algorithm``'s mean rank.

    Per-run metrics: the algorithm's runs are resampled with replacement
    within each task and re-ranked against the other algorithms.  Across-run
    metrics must be recomputed on resampled runs: pass ``resampled[task]``,
    an ``(n_samples, k)`` array of the algorithm's values, one row per resample.
    """
    rng = _rng(seed)
    total = np.zeros(n_samples)
    count = 0
    for task in _tasks(values):
        own = np.atleast_1d(np.asarray(values[algorithm][task], dtype=np.float64))
        others = [np.atleast_1d(np.asarray(values[a][task], dtype=np.float64)) for a in values if a != algorithm]
        fixed = np.concatenate(others) if others else np.zeros(0)
        if resampled is None:
            samples = own[rng.integers(0, own.size, size=(n_samples, own.size))]
        else:
            samples = np.asarray(resampled[task], dtype=np.float64).reshape(n_samples, -1)
        r = sample_ranks(fixed, samples, bigger_is_better)
        total += r.sum(axis=1)
        count += r.shape[1]
    dist = total / count
    return np.percentile(dist, [100 * alpha / 2, 100 * (1 - alpha / 2)])


@dataclass(frozen=True)
class Comparison:
    first: str
    second: str
    statistic: float  # mean rank of second minus mean rank of first
    p_value: float


def permutation_test(
    values: Values,
    first: str,
    second: str,
    bigger_is_better: bool,
    n_permutations: int = 1000,
    seed: int | np.random.Generator | None = 0,
    recompute: Callable[[str, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
) -> Comparison:
    """Two-sided test of ``mean rank(second) - mean rank(first)`` (both ranked among all algorithms).

    Per-run metrics permute the ranks of the two algorithms within each task;
    across-run metrics need ``recompute(task, runs_for_first, runs_for_second)``
    returning both values after the pooled runs were split that way.
    """
    rng = _rng(seed)
    r = ranks(values, bigger_is_better)
    observed = np.mean(np.concatenate(list(r[second].values()))) - np.mean(np.concatenate(list(r[first].values())))
    sum_a = np.zeros(n_permutations)
    sum_b = np.zeros(n_permutations)
    n_a = n_b = 0
    for task in r[first]:
        k1 = r[first][task].size
        if recompute is None:
            pooled = np.concatenate([r[first][task], r[second][task]])
            order = np.argsort(rng.random((n_permutations, pooled.size)), axis=1)
            perm = pooled[order]
            sum_a += perm[:, :k1].sum(axis=1)
            sum_b += perm[:, k1:].sum(axis=1)
            n_a, n_b = n_a + k1, n_b + pooled.size - k1
            continue
        n1 = np.atleast_1d(values[first][task]).size
        n2 = np.atleast_1d(values[second][task]).size
        for k in range(n_permutations):
            order = rng.permutation(n1 + n2)
            v1, v2 = recompute(task, order[:n1], order[n1:])
            sample = {a: dict(per_task) for a, per_task in values.items()}
            sample[first][task], sample[second][task] = v1, v2
            rr = ranks(sample, bigger_is_better)
            sum_a[k] += rr[first][task].sum()
            sum_b[k] += rr[second][task].sum()
        n_a, n_b = n_a + n1, n_b + n2
    null = sum_b / n_b - sum_a / n_a
    p = float(np.mean(np.abs(null) >= abs(observed) - 1e-12))
    return Comparison(first, second, float(observed), p)


def benjamini_yekutieli(p_values: Sequence[float], alpha: float = 0.05) -> np.ndarray:
    """Which comparisons are significant, with the reference's Benjamini-Yekutieli thresholds.

    The i-th smallest p-value (of ``m``) is compared with ``i / (m c(i)) alpha``,
    ``c(i) = 1 + 1/2 + ... + 1/i``, as rl-reliability-metrics' ``stats_utils`` does.
    """
    p = np.asarray(p_values, dtype=np.float64)
    m = p.size
    if m == 0:
        return np.zeros(0, bool)
    i = np.arange(1, m + 1)
    thresholds = i / (m * np.cumsum(1.0 / i)) * alpha
    order = np.argsort(p, kind="stable")
    reject = np.zeros(m, bool)
    reject[order] = p[order] <= thresholds
    return reject

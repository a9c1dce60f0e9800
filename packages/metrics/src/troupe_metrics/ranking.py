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


def normalised_mean_ranks(values: Values, bigger_is_better: bool) -> dict[str, float]:
    """Mean ranks on the scale ``1..n_algorithms`` (the reference plotter's "normalized mean rank").

    Each rank is scaled by ``n_algorithms / n_values`` of its task: for per-run
    metrics with ``n`` runs everywhere that is the reference's division by ``n``;
    across-run metrics (one value per algorithm and task) are unchanged.
    """
    r = ranks(values, bigger_is_better)
    n_algos = len(r)
    scaled: dict[str, list[np.ndarray]] = {a: [] for a in r}
    for task in _tasks(values):
        n_values = sum(r[a][task].size for a in r)
        for a in r:
            scaled[a].append(r[a][task] * n_algos / n_values)
    return {a: float(np.mean(np.concatenate(parts))) for a, parts in scaled.items()}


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


# ``recompute(task, first_runs, second_runs)``: the metric of each side after the pooled runs of
# the two algorithms (first's, then second's) were split into the index sets ``first_runs``
# ``(n_permutations, n_first)`` and ``second_runs`` ``(n_permutations, n_second)``; it returns
# both sides' values, ``(n_permutations,)`` each.
Recompute = Callable[[str, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def permutation_test(
    values: Values,
    first: str,
    second: str,
    bigger_is_better: bool,
    n_permutations: int = 1000,
    seed: int | np.random.Generator | None = 0,
    recompute: Recompute | None = None,
    n_runs: Mapping[str, tuple[int, int]] | None = None,
) -> Comparison:
    """Two-sided test of ``mean rank(second) - mean rank(first)`` (both ranked among all algorithms).

    ``p = mean(|null| >= |observed|)`` over ``n_permutations`` random splits,
    as rl-reliability-metrics' ``compare_algorithms``.  Per-run metrics permute
    the two algorithms' ranks within each task.  Across-run metrics (one value
    per task) permute the *runs*: give ``n_runs[task] = (runs of first, runs of
    second)`` and ``recompute`` (see :data:`Recompute`), which computes the
    metric on each random split of the pooled runs.
    """
    if (recompute is None) != (n_runs is None):
        raise ValueError("an across-run permutation test needs both recompute and n_runs (the runs per task)")
    rng = _rng(seed)
    r = ranks(values, bigger_is_better)
    observed = np.mean(np.concatenate(list(r[second].values()))) - np.mean(np.concatenate(list(r[first].values())))
    sum_a = np.zeros(n_permutations)
    sum_b = np.zeros(n_permutations)
    n_a = n_b = 0
    for task in r[first]:
        if recompute is None:
            k1 = r[first][task].size
            pooled = np.concatenate([r[first][task], r[second][task]])
            perm = pooled[_permutations(rng, n_permutations, pooled.size)]
            sum_a += perm[:, :k1].sum(axis=1)
            sum_b += perm[:, k1:].sum(axis=1)
            n_a, n_b = n_a + k1, n_b + pooled.size - k1
            continue
        if task not in n_runs:
            raise ValueError(f"n_runs has no entry for task {task!r}; give (runs of {first}, runs of {second})")
        n1, n2 = n_runs[task]
        order = _permutations(rng, n_permutations, n1 + n2)
        v1, v2 = recompute(task, order[:, :n1], order[:, n1:])
        v1 = np.asarray(v1, dtype=np.float64).reshape(n_permutations, -1)
        v2 = np.asarray(v2, dtype=np.float64).reshape(n_permutations, -1)
        others = [
            np.atleast_1d(np.asarray(values[a][task], dtype=np.float64)) for a in values if a not in (first, second)
        ]
        fixed = np.concatenate(others) if others else np.zeros(0)
        rr = sample_ranks(fixed, np.concatenate([v1, v2], axis=1), bigger_is_better)
        sum_a += rr[:, : v1.shape[1]].sum(axis=1)
        sum_b += rr[:, v1.shape[1] :].sum(axis=1)
        n_a, n_b = n_a + v1.shape[1], n_b + v2.shape[1]
    null = sum_b / n_b - sum_a / n_a
    p = float(np.mean(np.abs(null) >= abs(observed) - 1e-12))
    return Comparison(first, second, float(observed), p)


def _permutations(rng: np.random.Generator, n: int, size: int) -> np.ndarray:
    """``n`` random permutations of ``range(size)``, one per row."""
    return np.argsort(rng.random((n, size)), axis=1)


CORRECTIONS = ("benjamini-yekutieli", "bonferroni")


def correction_thresholds(n_comparisons: int, alpha: float = 0.05, method: str = "benjamini-yekutieli") -> np.ndarray:
    """The p-value thresholds of rl-reliability-metrics' ``multiple_comparisons_correction``.

    Benjamini-Yekutieli: ``i / (m c(i)) alpha`` for ``i = 1..m``, with
    ``c(i) = 1 + 1/2 + ... + 1/i``; the i-th threshold is for the i-th smallest
    p-value.  Bonferroni: ``alpha / m`` for every comparison.  ``m`` is the
    number of comparisons (the reference takes ``n`` algorithms and uses
    ``m = n (n - 1) / 2``).
    """
    if method not in CORRECTIONS:
        raise ValueError(f"method must be one of {CORRECTIONS}, got {method!r}")
    if n_comparisons < 0:
        raise ValueError(f"n_comparisons must be >= 0, got {n_comparisons}")
    i = np.arange(1, n_comparisons + 1)
    if method == "bonferroni":
        return np.full(n_comparisons, alpha / max(n_comparisons, 1))
    return i / (n_comparisons * np.cumsum(1.0 / i)) * alpha


def significant(
    p_values: Sequence[float], alpha: float = 0.05, method: str = "benjamini-yekutieli"
) -> tuple[np.ndarray, np.ndarray]:
    """``(reject, threshold)`` per comparison, in the order given.

    As the reference's plotter: each p-value is compared with the threshold of
    its rank among the sorted p-values (ties keep their order), and rejected
    when **strictly** below it (``p < t``).
    """
    p = np.asarray(p_values, dtype=np.float64)
    sorted_thresholds = correction_thresholds(p.size, alpha, method)
    thresholds = np.empty(p.size)
    thresholds[np.argsort(p, kind="stable")] = sorted_thresholds
    return p < thresholds, thresholds

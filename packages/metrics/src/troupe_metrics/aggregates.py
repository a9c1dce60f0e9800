"""Aggregate scores over tasks with stratified bootstrap intervals, as rliable defines them.

Scores are ``(runs, tasks)`` arrays, normalised by the caller.  Every random
result takes a ``seed`` (or a ``numpy.random.Generator``), so it repeats
exactly; rliable itself can only be made reproducible through the global
``np.random.seed``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy import stats

Scores = np.ndarray
RngLike = int | np.random.Generator | None


def _rng(seed: RngLike) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def _check(scores: Scores) -> np.ndarray:
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim != 2 or 0 in s.shape:
        raise ValueError(f"scores must be a non-empty (runs, tasks) array, got shape {s.shape}")
    if np.isnan(s).any():
        raise ValueError("scores hold NaN; drop or fill the missing runs first")
    return s


def aggregate_mean(scores: Scores) -> float:
    """Mean over tasks of the mean over runs."""
    return float(_check(scores).mean(axis=0).mean())


def aggregate_median(scores: Scores) -> float:
    """Median over tasks of the mean over runs (not the median of all scores)."""
    return float(np.median(_check(scores).mean(axis=0)))


def aggregate_iqm(scores: Scores) -> float:
    """Interquartile mean of all runs x tasks: ``scipy.stats.trim_mean(., 0.25)`` of the flattened scores."""
    return float(stats.trim_mean(_check(scores), 0.25, axis=None))


def aggregate_optimality_gap(scores: Scores, gamma: float = 1.0) -> float:
    """``gamma - mean(min(score, gamma))``: how far below ``gamma`` the scores fall (smaller is better)."""
    return float(gamma - np.minimum(_check(scores), gamma).mean())


def probability_of_improvement(x: Scores, y: Scores) -> float:
    """P(X > Y): per task the Mann-Whitney ``U / (n_x n_y)`` (ties count half), averaged over tasks."""
    x, y = _check(x), _check(y)
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y need the same tasks, got {x.shape[1]} and {y.shape[1]}")
    probs = []
    for m in range(x.shape[1]):
        a, b = x[:, m][:, None], y[:, m][None, :]
        probs.append(float(((a > b) + 0.5 * (a == b)).mean()))
    return float(np.mean(probs))


AGGREGATES: dict[str, Callable[[Scores], float]] = {
    "median": aggregate_median,
    "iqm": aggregate_iqm,
    "mean": aggregate_mean,
    "optimality_gap": aggregate_optimality_gap,
}


def stratified_bootstrap(scores: Scores, reps: int, rng: np.random.Generator, task_bootstrap: bool = False):
    """Yield resampled ``(runs, tasks)`` arrays: runs drawn with replacement within each task."""
    s = _check(scores)
    n_runs, n_tasks = s.shape
    columns = np.arange(n_tasks)
    for _ in range(reps):
        rows = rng.integers(0, n_runs, size=(n_runs, n_tasks))
        tasks = rng.integers(0, n_tasks, size=n_tasks) if task_bootstrap else columns
        yield s[rows[:, tasks], tasks[None, :]]


def interval_estimates(
    score_dict: Mapping[str, Scores],
    func: Callable[[Scores], float | Sequence[float]],
    reps: int = 2000,
    confidence: float = 0.95,
    seed: RngLike = 0,
    task_bootstrap: bool = False,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``(point estimates, intervals)`` per algorithm; each interval is ``(2, n_outputs)``: lower, upper.

    Percentile intervals of ``func`` over stratified bootstrap resamples (rliable's
    ``get_interval_estimates`` with ``method="percentile"``).
    """
    rng = _rng(seed)
    points, intervals = {}, {}
    lo, hi = 100 * (1 - confidence) / 2, 100 * (1 + confidence) / 2
    for name, scores in score_dict.items():
        points[name] = np.atleast_1d(np.asarray(func(_check(scores)), dtype=np.float64))
        samples = np.array([np.atleast_1d(func(s)) for s in stratified_bootstrap(scores, reps, rng, task_bootstrap)])
        intervals[name] = np.stack([np.percentile(samples, lo, axis=0), np.percentile(samples, hi, axis=0)])
    return points, intervals


def probability_of_improvement_intervals(
    pairs: Mapping[str, tuple[Scores, Scores]], reps: int = 2000, confidence: float = 0.95, seed: RngLike = 0
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """P(X > Y) per pair ``"X,Y"`` with intervals from resampling X and Y independently within each task."""
    rng = _rng(seed)
    points, intervals = {}, {}
    lo, hi = 100 * (1 - confidence) / 2, 100 * (1 + confidence) / 2
    for name, (x, y) in pairs.items():
        points[name] = probability_of_improvement(x, y)
        xs = stratified_bootstrap(x, reps, rng)
        ys = stratified_bootstrap(y, reps, rng)
        samples = np.array([probability_of_improvement(a, b) for a, b in zip(xs, ys)])
        intervals[name] = np.array([np.percentile(samples, lo), np.percentile(samples, hi)])
    return points, intervals


def performance_profile(scores: Scores, taus: Sequence[float], use_score_distribution: bool = True) -> np.ndarray:
    """Fraction of runs x tasks scoring strictly above each ``tau``.

    With ``use_score_distribution=False``: the fraction of tasks whose mean over runs does.
    """
    s = _check(scores)
    values = s.reshape(-1) if use_score_distribution else s.mean(axis=0)
    taus = np.asarray(taus, dtype=np.float64)
    return (values[None, :] > taus[:, None]).mean(axis=1)


def performance_profiles(
    score_dict: Mapping[str, Scores],
    taus: Sequence[float],
    reps: int = 2000,
    confidence: float = 0.95,
    seed: RngLike = 0,
    use_score_distribution: bool = True,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Profiles per algorithm with stratified-bootstrap percentile bands ``(2, len(taus))``."""
    return interval_estimates(
        score_dict, lambda s: performance_profile(s, taus, use_score_distribution), reps, confidence, seed
    )

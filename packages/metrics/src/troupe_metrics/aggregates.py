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
    """Interquartile mean of all runs x tasks: ``scipy.stats.trim_mean(., 0.25)`` of the flattened scores.

    ``int(0.25 n)`` scores are cut from each end, as scipy cuts (computed here without its overhead,
    since the bootstrap calls this once per resample).
    """
    flat = np.sort(_check(scores), axis=None)
    cut = int(0.25 * flat.size)
    return float(flat[cut : flat.size - cut].mean())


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
    """Yield resampled ``(runs, tasks)`` arrays: runs drawn with replacement within each task.

    ``task_bootstrap=True`` also draws the tasks with replacement; each drawn
    column gets its own run resample, so a task drawn twice is two different
    resamples of its runs (rliable's ``StratifiedBootstrap``: ``s[runs, tasks]``).
    """
    s = _check(scores)
    n_runs, n_tasks = s.shape
    columns = np.arange(n_tasks)
    for _ in range(reps):
        rows = rng.integers(0, n_runs, size=(n_runs, n_tasks))
        tasks = rng.integers(0, n_tasks, size=n_tasks) if task_bootstrap else columns
        yield s[rows, tasks[None, :]]


METHODS = ("percentile", "basic", "bc", "bca")


def _bounds(
    samples: np.ndarray, point: np.ndarray, confidence: float, method: str, jackknife: np.ndarray | None = None
) -> np.ndarray:
    """``(2, k)`` lower and upper bounds from bootstrap ``samples`` ``(reps, k)`` of the estimate ``point`` ``(k,)``.

    The definitions of ``arch``'s ``conf_int`` (which rliable calls):
    ``percentile``: the percentiles of the samples; ``basic``: ``2 point``
    minus the opposite percentile; ``bc``: percentiles moved by the bias
    ``z0 = Phi^-1(mean(samples < point))``; ``bca``: also accelerated by
    ``a = sum(u^3) / (6 sum(u^2)^1.5)``, ``u`` the leave-one-run-out jackknife
    estimates' deviations from their mean.  (For a function with several
    outputs arch subtracts the mean over all outputs; we take each output's own.)
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie strictly between 0 and 1, got {confidence}")
    alpha = (1 - confidence) / 2
    z = stats.norm.ppf([alpha, 1 - alpha])[None, :]  # 1 x 2
    if method in ("percentile", "basic"):
        percentiles = np.tile([100 * alpha, 100 * (1 - alpha)], (point.size, 1))
    elif method in ("bc", "bca"):
        p = (samples < point[None, :]).mean(axis=0)
        if p.min() <= 0 or p.max() >= 1:
            raise ValueError(
                f"the {method} interval needs bootstrap samples on both sides of the estimate, but a share of "
                f"{p.min():g}..{p.max():g} lies below it (an extreme or discrete statistic); use method='percentile'"
            )
        z0 = stats.norm.ppf(p)[:, None]
        a = np.zeros((point.size, 1)) if method == "bc" else _acceleration(jackknife)
        percentiles = 100 * stats.norm.cdf(z0 + (z0 + z) / (1 - a * (z0 + z)))
    else:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    lower = np.array([np.percentile(samples[:, i], percentiles[i, 0]) for i in range(point.size)])
    upper = np.array([np.percentile(samples[:, i], percentiles[i, 1]) for i in range(point.size)])
    if method == "basic":
        lower, upper = 2 * point - upper, 2 * point - lower
    return np.stack([lower, upper])


def _acceleration(jackknife: np.ndarray | None) -> np.ndarray:
    if jackknife is None:
        raise ValueError("method='bca' is not available here (it needs a leave-one-run-out jackknife)")
    u = jackknife.mean(axis=0) - jackknife
    numerator = (u**3).sum(axis=0)
    denominator = 6 * (u**2).sum(axis=0) ** 1.5
    if np.any(denominator <= np.abs(numerator) * np.finfo(np.float64).eps) or np.any(denominator == 0):
        raise ValueError("the jackknife estimates do not vary, so the BCa acceleration is undefined; use method='bc'")
    return (numerator / denominator)[:, None]


def _outputs(func: Callable[[Scores], float | Sequence[float]], scores: np.ndarray) -> np.ndarray:
    return np.atleast_1d(np.asarray(func(scores), dtype=np.float64))


def interval_estimates(
    score_dict: Mapping[str, Scores],
    func: Callable[[Scores], float | Sequence[float]],
    reps: int = 2000,
    confidence: float = 0.95,
    seed: RngLike = 0,
    task_bootstrap: bool = False,
    method: str = "percentile",
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``(point estimates, intervals)`` per algorithm; each interval is ``(2, n_outputs)``: lower, upper.

    Intervals of ``func`` over stratified bootstrap resamples (rliable's
    ``get_interval_estimates``); ``method`` is ``"percentile"`` (rliable's
    default), ``"basic"``, ``"bc"`` (bias-corrected) or ``"bca"`` (bias-corrected
    and accelerated), defined as in :func:`_bounds`.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    rng = _rng(seed)
    points, intervals = {}, {}
    for name, scores in score_dict.items():
        s = _check(scores)
        points[name] = _outputs(func, s)
        samples = np.array([_outputs(func, r) for r in stratified_bootstrap(s, reps, rng, task_bootstrap)])
        jackknife = None
        if method == "bca":
            if s.shape[0] < 2:
                raise ValueError(f"{name!r}: the BCa interval needs at least 2 runs for its jackknife")
            jackknife = np.array([_outputs(func, np.delete(s, i, axis=0)) for i in range(s.shape[0])])
        intervals[name] = _bounds(samples, points[name], confidence, method, jackknife)
    return points, intervals


def probability_of_improvement_intervals(
    pairs: Mapping[str, tuple[Scores, Scores]],
    reps: int = 2000,
    confidence: float = 0.95,
    seed: RngLike = 0,
    method: str = "percentile",
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """P(X > Y) per pair ``"X,Y"`` with intervals from resampling X and Y independently within each task.

    ``method``: ``"percentile"``, ``"basic"`` or ``"bc"`` (BCa needs a joint jackknife of two samples).
    """
    if method not in METHODS[:3]:
        raise ValueError(f"method must be one of {METHODS[:3]} for the probability of improvement, got {method!r}")
    rng = _rng(seed)
    points, intervals = {}, {}
    for name, (x, y) in pairs.items():
        points[name] = probability_of_improvement(x, y)
        xs = stratified_bootstrap(x, reps, rng)
        ys = stratified_bootstrap(y, reps, rng)
        samples = np.array([[probability_of_improvement(a, b)] for a, b in zip(xs, ys)])
        intervals[name] = _bounds(samples, np.array([points[name]]), confidence, method)[:, 0]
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
    method: str = "percentile",
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Profiles per algorithm with stratified-bootstrap bands ``(2, len(taus))`` (percentile by default)."""
    return interval_estimates(
        score_dict,
        lambda s: performance_profile(s, taus, use_score_distribution),
        reps,
        confidence,
        seed,
        method=method,
    )

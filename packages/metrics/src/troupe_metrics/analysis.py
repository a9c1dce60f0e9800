"""The reliability analysis of a set of runs: metric values, mean ranks and their intervals.

Parameters are chosen from the data so that any logging interval works
(rl-reliability-metrics' fixed defaults assume 2M steps evaluated every
<99k steps): eval points are the runs' aligned evaluation steps, the DT
window spans ``dt_window`` evaluations (on the differenced curve, so one
evaluation shorter, as the reference's example config), the across-run
window is one evaluation interval, and every metric uses the reference's
``curve_range`` baseline.  Each (task, algorithm) uses its best
configuration (as for maximum returns).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from troupe_metrics import ranking, reliability
from troupe_metrics.align import align
from troupe_metrics.paper import best_configuration
from troupe_metrics.runs import Curve, RunSet

METRICS = ("DT", "SRT", "LRT", "DR", "RR")
BIGGER_IS_BETTER = {"DT": False, "SRT": True, "LRT": False, "DR": False, "RR": True}


@dataclass
class ReliabilityResult:
    values: dict[str, dict[str, dict[str, np.ndarray]]]  # metric -> algorithm -> task -> values
    mean_ranks: dict[str, dict[str, float]]  # metric -> algorithm -> mean rank
    intervals: dict[str, dict[str, np.ndarray]]  # metric -> algorithm -> [lo, hi]


def _aligned_curves(runs: RunSet, metric: str) -> tuple[np.ndarray, list[Curve]]:
    grid, values = align([r.curve(metric) for r in runs])
    keep = ~np.isnan(values).any(axis=0)
    if keep.sum() < 3:
        raise ValueError(f"{runs.algorithms} on {runs.tasks}: fewer than 3 evaluations shared by every seed")
    grid = grid[keep]
    return grid, [Curve(grid, v[keep]) for v in values]


def metric_value(
    name: str, curves: list[Curve], grid: np.ndarray, dt_window: int = 4, alpha: float = 0.05
) -> np.ndarray:
    """One metric for the runs of one (task, algorithm): per run (DT, SRT, LRT) or one value (DR, RR)."""
    spacing = float(np.median(np.diff(grid)))
    if name == "DT":
        points = grid[dt_window:] if grid.size > dt_window else grid[-1:]
        dt = reliability.dispersion_across_time(
            curves, window_size=spacing * (dt_window - 1) + 1, eval_points=points, baseline="curve_range"
        )
        return np.median(dt, axis=1)
    if name == "SRT":
        return reliability.short_term_risk(curves, alpha, baseline="curve_range")
    if name == "LRT":
        return reliability.long_term_risk(curves, alpha, baseline="curve_range")
    if name == "DR":
        return np.array([np.median(reliability.dispersion_across_runs(curves, grid, spacing, None, "curve_range"))])
    if name == "RR":
        return np.array([np.median(reliability.risk_across_runs(curves, alpha, grid, spacing, None, "curve_range"))])
    raise ValueError(f"unknown reliability metric {name!r}; metrics are {METRICS}")


def _across_run_samples(name: str, curves: list[Curve], idx: np.ndarray, alpha: float = 0.05) -> np.ndarray:
    """DR or RR recomputed on resampled runs, vectorised: ``idx`` is ``(n_samples, n_runs)``; returns ``(n_samples,)``.

    The same computation as :func:`metric_value` (the curves are aligned, so the
    nearest step is the eval point itself).
    """
    values = np.stack([c.values for c in curves])  # runs x points
    ranges = np.array([reliability._baseline(c, "curve_range") for c in curves])
    if name == "DR":
        raw_ranges = np.array([reliability.curve_range(c) for c in curves])
        sample = values[idx]  # samples x runs x points
        q75, q25 = np.percentile(sample, [75, 25], axis=1)
        return np.median(q75 - q25, axis=1) / np.median(raw_ranges[idx], axis=1)
    scaled = (values / ranges[:, None])[idx]
    var = np.percentile(scaled, 100 * alpha, axis=1)  # samples x points
    tail = (scaled <= var[:, None, :]) | np.isclose(scaled, var[:, None, :], rtol=1e-12, atol=0.0)
    cvar = (scaled * tail).sum(axis=1) / tail.sum(axis=1)
    return np.median(cvar, axis=1)


def reliability_analysis(
    runs: RunSet, metric: str = "return", n_bootstrap: int = 1000, seed: int = 0, dt_window: int = 4
) -> ReliabilityResult:
    """DT, SRT, LRT, DR and RR per (task, algorithm), ranked per task, with bootstrap intervals of the mean ranks.

    Per-run metrics are collapsed by the median over eval points (one timeframe);
    the across-run metrics' intervals recompute the metric on resampled runs.
    """
    values: dict[str, dict[str, dict[str, np.ndarray]]] = {m: {} for m in METRICS}
    curves_of: dict[tuple[str, str], tuple[np.ndarray, list[Curve]]] = {}
    for (task, algorithm), group in runs.group_by("task", "algorithm").items():
        _, _, best = best_configuration(group, metric)
        grid, curves = _aligned_curves(best, metric)
        curves_of[(task, algorithm)] = (grid, curves)
        for name in METRICS:
            values[name].setdefault(algorithm, {})[task] = metric_value(name, curves, grid, dt_window)
    rng = np.random.default_rng(seed)
    mean_ranks, intervals = {}, {}
    for name in METRICS:
        table = values[name]
        if len(table) < 2:
            continue
        bigger = BIGGER_IS_BETTER[name]
        mean_ranks[name] = ranking.mean_ranks(table, bigger)
        intervals[name] = {}
        for algorithm in table:
            resampled = None
            if name in ("DR", "RR"):
                resampled = {}
                for task in table[algorithm]:
                    curves = curves_of[(task, algorithm)][1]
                    idx = rng.integers(0, len(curves), size=(n_bootstrap, len(curves)))
                    resampled[task] = _across_run_samples(name, curves, idx)[:, None]
            intervals[name][algorithm] = ranking.bootstrap_mean_rank(
                table, algorithm, bigger, n_bootstrap, seed=rng, resampled=resampled
            )
    return ReliabilityResult(values, mean_ranks, intervals)

"""The reliability analysis of a set of runs: metric values, mean ranks and their intervals.

Parameters are chosen from the data so that any logging interval works
(rl-reliability-metrics' fixed defaults assume 2M steps evaluated every
<99k steps): eval points are the runs' aligned evaluation steps, the DT
window spans ``dt_window`` evaluations (on the differenced curve, so one
evaluation shorter, as the reference's example config), the across-run
window is one evaluation interval at every second evaluation (every one for
runs of at most 10), and every metric uses the reference's
``curve_range`` baseline.  Each (task, algorithm) uses its best
configuration (as for maximum returns).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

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
    curves: dict[tuple[str, str], tuple[np.ndarray, list[Curve]]] = field(default_factory=dict, repr=False)


def _aligned_curves(runs: RunSet, metric: str) -> tuple[np.ndarray, list[Curve]]:
    grid, values = align([r.curve(metric) for r in runs])
    keep = ~np.isnan(values).any(axis=0)
    if keep.sum() < 3:
        raise ValueError(f"{runs.algorithms} on {runs.tasks}: fewer than 3 evaluations shared by every seed")
    grid = grid[keep]
    return grid, [Curve(grid, v[keep]) for v in values]


def across_run_points(grid: np.ndarray) -> np.ndarray:
    """Indices of the eval points of DR and RR: every second evaluation once there are more than 10
    (the reference's example config takes 20 points over 2M steps evaluated every 50k), else all."""
    return np.arange(1, grid.size, 2) if grid.size > 10 else np.arange(grid.size)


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
    points = grid[across_run_points(grid)]
    if name == "DR":
        return np.array([np.median(reliability.dispersion_across_runs(curves, points, spacing, None, "curve_range"))])
    if name == "RR":
        return np.array([np.median(reliability.risk_across_runs(curves, alpha, points, spacing, None, "curve_range"))])
    raise ValueError(f"unknown reliability metric {name!r}; metrics are {METRICS}")


@dataclass(frozen=True)
class _RunMatrix:
    """The aligned runs of one (task, algorithm) as arrays, for vectorised resampling."""

    values: np.ndarray  # runs x points
    ranges: np.ndarray  # curve_range per run (0 replaced by 1, as the baseline does)
    raw_ranges: np.ndarray  # curve_range per run

    @classmethod
    def of(cls, curves: list[Curve]) -> _RunMatrix:
        """Values at the across-run eval points; curve ranges of the whole curves."""
        raw = np.array([reliability.curve_range(c) for c in curves])
        values = np.stack([c.values for c in curves])
        return cls(values[:, across_run_points(curves[0].steps)], np.where(np.abs(raw) > 1e-12, raw, 1.0), raw)

    def __add__(self, other: _RunMatrix) -> _RunMatrix:
        return _RunMatrix(
            np.concatenate([self.values, other.values]),
            np.concatenate([self.ranges, other.ranges]),
            np.concatenate([self.raw_ranges, other.raw_ranges]),
        )


def _quantile_last(sorted_values: np.ndarray, q: float) -> np.ndarray:
    """Linear-interpolation quantile along the last axis of an array sorted along it (numpy's default method)."""
    n = sorted_values.shape[-1]
    pos = q * (n - 1)
    lo = int(np.floor(pos))
    hi = min(lo + 1, n - 1)
    frac = pos - lo
    return sorted_values[..., lo] * (1 - frac) + sorted_values[..., hi] * frac


def _across_run_samples(name: str, runs: _RunMatrix | list[Curve], idx: np.ndarray, alpha: float = 0.05) -> np.ndarray:
    """DR or RR recomputed on resampled runs, vectorised: ``idx`` is ``(n_samples, k)``; returns ``(n_samples,)``.

    The same computation as :func:`metric_value` (the curves are aligned, so the
    nearest step is the eval point itself).
    """
    m = runs if isinstance(runs, _RunMatrix) else _RunMatrix.of(runs)
    if name == "DR":
        sample = np.sort(m.values.T[:, idx], axis=-1)  # points x samples x runs, sorted over runs
        spread = _quantile_last(sample, 0.75) - _quantile_last(sample, 0.25)  # points x samples
        return np.median(spread, axis=0) / np.median(m.raw_ranges[idx], axis=1)
    scaled = np.sort((m.values / m.ranges[:, None]).T[:, idx], axis=-1)
    var = _quantile_last(scaled, alpha)[..., None]  # points x samples x 1
    tail = (scaled <= var) | (np.abs(scaled - var) <= 1e-12 * np.abs(var))
    cvar = (scaled * tail).sum(axis=-1) / tail.sum(axis=-1)
    return np.median(cvar, axis=0)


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
    matrices = {key: _RunMatrix.of(curves) for key, (_, curves) in curves_of.items()}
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
                    matrix = matrices[(task, algorithm)]
                    n = matrix.values.shape[0]
                    resampled[task] = _across_run_samples(name, matrix, rng.integers(0, n, size=(n_bootstrap, n)))[
                        :, None
                    ]
            intervals[name][algorithm] = ranking.bootstrap_mean_rank(
                table, algorithm, bigger, n_bootstrap, seed=rng, resampled=resampled
            )
    return ReliabilityResult(values, mean_ranks, intervals, curves_of)


class Tested(NamedTuple):
    """One pairwise permutation test, with the corrected threshold it was held against."""

    comparison: ranking.Comparison
    significant: bool
    threshold: float


def pairwise_comparisons(
    result: ReliabilityResult,
    n_permutations: int = 1000,
    seed: int = 0,
    alpha: float = 0.05,
    correction: str = "benjamini-yekutieli",
) -> dict[str, list[Tested]]:
    """Permutation tests of every pair of algorithms per metric, corrected for multiple comparisons.

    Returns ``{metric: [Tested(comparison, significant, threshold), ...]}``
    (``correction`` as :func:`troupe_metrics.ranking.correction_thresholds`;
    significant means ``p < threshold``, as the reference).  Every test is
    :func:`troupe_metrics.ranking.permutation_test`: per-run metrics permute the
    two algorithms' ranks within each task; DR and RR recompute the metric on
    the two algorithms' runs pooled and split at random, which needs both to
    share their evaluation steps (other pairs are left out).
    """
    rng = np.random.default_rng(seed)
    out: dict[str, list[Tested]] = {}
    for name, table in result.values.items():
        algos = list(table)
        if len(algos) < 2:
            continue
        bigger = BIGGER_IS_BETTER[name]
        tests = []
        for i, first in enumerate(algos):
            for second in algos[i + 1 :]:
                across = _across_run_inputs(name, result.curves, first, second, sorted(table[first]))
                if across is False:
                    continue
                recompute, n_runs = across if across else (None, None)
                tests.append(
                    ranking.permutation_test(
                        table, first, second, bigger, n_permutations, seed=rng, recompute=recompute, n_runs=n_runs
                    )
                )
        reject, thresholds = ranking.significant([t.p_value for t in tests], alpha, correction)
        out[name] = [Tested(t, bool(r), float(h)) for t, r, h in zip(tests, reject, thresholds)]
    return out


def _across_run_inputs(name: str, curves_of, first: str, second: str, tasks: list[str]):
    """``(recompute, n_runs)`` for DR and RR; None for per-run metrics; False where the grids differ."""
    if name not in ("DR", "RR"):
        return None
    pooled: dict[str, _RunMatrix] = {}
    n_runs: dict[str, tuple[int, int]] = {}
    for task in tasks:
        grid_a, runs_a = curves_of[(task, first)]
        grid_b, runs_b = curves_of[(task, second)]
        if grid_a.shape != grid_b.shape or not np.allclose(grid_a, grid_b):
            return False
        pooled[task] = _RunMatrix.of(runs_a) + _RunMatrix.of(runs_b)
        n_runs[task] = (len(runs_a), len(runs_b))

    def recompute(task: str, first_runs: np.ndarray, second_runs: np.ndarray):
        return _across_run_samples(name, pooled[task], first_runs), _across_run_samples(name, pooled[task], second_runs)

    return recompute, n_runs

"""Chan et al.'s metrics on rollouts of a fixed policy (rl-reliability-metrics' ``metrics_offline``).

A rollout set is the returns of one policy's evaluation episodes: a 1-D array,
or the reference's ``2 x n`` array (row 0 an index, row 1 the returns).
``baseline="median_perf"`` divides by the set's median return.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from troupe_metrics.curve_ops import band, cvar, dispersion_fn


def _returns(rollouts: np.ndarray) -> np.ndarray:
    r = np.asarray(rollouts, dtype=np.float64)
    if r.ndim == 2 and r.shape[0] == 2:
        r = r[1]
    if r.ndim != 1 or r.size == 0:
        raise ValueError(f"a rollout set must be returns (n,) or a 2 x n array (index, returns), got shape {r.shape}")
    if np.isnan(r).any():
        raise ValueError("a rollout set holds NaN returns; drop them first")
    return r


def _sets(rollout_sets: Sequence[np.ndarray]) -> list[np.ndarray]:
    sets = [_returns(r) for r in rollout_sets]
    if not sets:
        raise ValueError("no rollout sets given")
    return sets


def _divisor(returns: np.ndarray, baseline: str | float | None) -> float:
    if baseline is None:
        return 1.0
    if baseline == "median_perf":
        return float(np.median(returns))
    if isinstance(baseline, (int, float)) and not isinstance(baseline, bool):
        return float(baseline)
    raise ValueError(f"baseline must be None, 'median_perf' or a number, got {baseline!r}")


def dispersion_across_rollouts(
    rollout_sets: Sequence[np.ndarray], baseline: str | float | None = None, dispersion: str = "iqr"
) -> np.ndarray:
    """Dispersion of the returns in each set (``IqrAcrossRollouts``, or ``"mad"``, ``"std"`` with ddof 1)."""
    fn = dispersion_fn(dispersion)
    return np.array([fn(r) / _divisor(r, baseline) for r in _sets(rollout_sets)])


def risk_across_rollouts(
    rollout_sets: Sequence[np.ndarray], alpha: float = 0.05, baseline: str | float | None = None, tail: str = "lower"
) -> np.ndarray:
    """CVaR (lower by default) of the returns in each set, after dividing by the baseline."""
    return np.array([cvar(r / _divisor(r, baseline), alpha, tail) for r in _sets(rollout_sets)])


def median_performance_across_rollouts(
    rollout_sets: Sequence[np.ndarray], baseline: float | tuple[float, float] | None = None
) -> np.ndarray:
    """Median return of each set (``MedianPerfAcrossRollouts``); ``baseline`` as in ``median_performance``."""
    return np.array([np.median(band(r, baseline)) for r in _sets(rollout_sets)])

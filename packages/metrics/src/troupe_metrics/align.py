"""Putting the curves of several runs on one evaluation grid.

Rule (used by every across-run computation): when all curves share their
steps, those steps are the grid.  Otherwise the k-th grid point is the median
over runs of each run's k-th evaluation step, for k up to the shortest run's
length (EPyMARL evaluates when ``t_env - last_test >= interval``, so the k-th
evaluations of different seeds are a few steps apart).  A run's value at a
grid point is its value at its nearest step, if that step lies within
``tolerance`` (default: half the grid's median spacing); otherwise it is NaN.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from troupe_metrics.runs import Curve


def common_grid(curves: Sequence[Curve]) -> np.ndarray:
    if not curves:
        raise ValueError("no curves to align")
    first = curves[0].steps
    if all(c.steps.shape == first.shape and np.array_equal(c.steps, first) for c in curves):
        return first.copy()
    shortest = min(len(c) for c in curves)
    if shortest == 0:
        raise ValueError("cannot align an empty curve")
    return np.median(np.stack([c.steps[:shortest] for c in curves]), axis=0)


def align(
    curves: Sequence[Curve], grid: np.ndarray | None = None, tolerance: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(grid, values)`` with ``values[i, k]`` run ``i`` at ``grid[k]`` (NaN where it has no point near)."""
    grid = common_grid(curves) if grid is None else np.asarray(grid, dtype=np.float64)
    if tolerance is None:
        tolerance = 0.5 * float(np.median(np.diff(grid))) if grid.size > 1 else np.inf
    values = np.full((len(curves), grid.size), np.nan)
    for i, curve in enumerate(curves):
        if not len(curve):
            continue
        idx = (
            np.clip(np.searchsorted(curve.steps, grid), 1, len(curve) - 1)
            if len(curve) > 1
            else np.zeros(grid.size, int)
        )
        if len(curve) > 1:
            left = idx - 1
            idx = np.where(np.abs(curve.steps[left] - grid) <= np.abs(curve.steps[idx] - grid), left, idx)
        near = np.abs(curve.steps[idx] - grid) <= tolerance
        values[i, near] = curve.values[idx[near]]
    return grid, values

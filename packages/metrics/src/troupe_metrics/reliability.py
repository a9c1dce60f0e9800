"""Chan et al.'s reliability metrics, as google-research/rl-reliability-metrics defines them.

Curves are :class:`~troupe_metrics.runs.Curve` objects (or ``2 x n`` arrays:
steps, values), one per run of an (algorithm, task).  Windows and eval points
are in step units, as in the reference.  Every reference metric class has its
function here; :data:`REFERENCE` maps each class name to it (with the fixed
arguments that make it that class), and :func:`reference_metric` builds one by name:

Function (paper name): reference class(es); result shape; which way is better.

* :func:`dispersion_across_time` (DT): ``IqrWithinRuns``, ``MadWithinRuns``,
  ``StddevWithinRuns``; runs x points; smaller.
* :func:`high_frequency_energy`: ``HighFreqEnergyWithinRuns``; runs; smaller.
* :func:`short_term_risk` (SRT): ``LowerCVaROnDiffs``, ``UpperCVaROnDiffs``; runs; bigger.
* :func:`long_term_risk` (LRT): ``UpperCVaROnDrawdown`` [1]; runs; smaller.
* :func:`max_drawdown`: ``MaxDrawdown``; runs; smaller.
* :func:`risk_of_raw_values`: ``LowerCVaROnRaw``, ``UpperCVaROnRaw``; runs; bigger.
* :func:`median_performance`: ``MedianPerfDuringTraining``; runs x points; bigger.
* :func:`dispersion_across_runs` (DR): ``IqrAcrossRuns``, ``MadAcrossRuns``,
  ``StddevAcrossRuns``; points; smaller.
* :func:`risk_across_runs` (RR): ``LowerCVaROnAcross``, ``UpperCVaROnAcross``; points; bigger.
* :func:`dispersion_across_rollouts`: ``IqrAcrossRollouts``, ``MadAcrossRollouts``,
  ``StddevAcrossRollouts``; rollout sets; smaller.
* :func:`risk_across_rollouts`: ``LowerCVaRAcrossRollouts``, ``UpperCVaRAcrossRollouts``; sets; bigger.
* :func:`median_performance_across_rollouts`: ``MedianPerfAcrossRollouts``; sets; bigger.

[1] ``tail="lower"`` gives ``LowerCVaROnDrawdown``.

Where the reference is degenerate or not portable we differ, on purpose:

* CVaR: the reference keeps ``x <= VaR`` with ``VaR`` from
  ``scipy.stats.scoreatpercentile``, whose interpolation can land one ulp
  beyond tied values and leave the tail empty (NaN).  We also keep values
  within ``1e-12`` (relative) of the VaR, so tied values give their value.
* ``baseline="curve_range"`` on a run whose range is 0 (it never rises above
  its first value) leaves that run unnormalised instead of dividing by 0.
* LRT: the reference's ``LowerCVaROnDrawdown`` (named by its example config)
  is 0 for almost every run, since the drawdown is 0 at every running peak;
  the informative tail is the upper one, our default (``tail="upper"``).
* The low-pass filter runs in second-order sections, not the reference's
  transfer function, whose result depends on numpy's BLAS (see
  :func:`~troupe_metrics.curve_ops.lowpass_filter`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from troupe_metrics.curve_ops import (
    DISPERSIONS,
    CurveLike,
    across_runs,
    as_curves,
    band,
    baseline_divisor,
    curve_range,
    cvar,
    differences,
    dispersion_fn,
    drawdown,
    iqr,
    lowpass_filter,
    mad,
    std,
    trailing_windows,
    valid_eval_points,
    window_and_points,
)
from troupe_metrics.rollouts import (
    dispersion_across_rollouts,
    median_performance_across_rollouts,
    risk_across_rollouts,
)
from troupe_metrics.runs import Curve

__all__ = [
    "BIGGER_IS_BETTER",
    "DISPERSIONS",
    "REFERENCE",
    "ReferenceMetric",
    "across_runs",
    "curve_range",
    "cvar",
    "differences",
    "dispersion_across_rollouts",
    "dispersion_across_runs",
    "dispersion_across_time",
    "drawdown",
    "high_frequency_energy",
    "iqr",
    "long_term_risk",
    "lowpass_filter",
    "mad",
    "max_drawdown",
    "median_performance",
    "median_performance_across_rollouts",
    "reference_metric",
    "risk_across_rollouts",
    "risk_across_runs",
    "risk_of_raw_values",
    "short_term_risk",
    "std",
    "valid_eval_points",
]


# ----------------------------------------------------------------- within runs
def dispersion_across_time(
    curves: Sequence[CurveLike],
    window_size: float | None = None,
    eval_points: Sequence[float] | None = None,
    baseline: str | float | None = None,
    dispersion: str = "iqr",
) -> np.ndarray:
    """DT: dispersion of the differenced curve in a trailing window at each eval point (``runs x points``).

    ``dispersion`` is ``"iqr"`` (``IqrWithinRuns``), ``"mad"`` or ``"std"``
    (ddof 1).  ``window_size=None`` spans all the steps the (differenced)
    curves share, so there is one value, at the last shared step;
    ``eval_points=None`` takes every shared step with a full window before it.
    ``baseline="curve_range"`` divides by each run's ``curve_range`` of the raw
    curve.  The reference's example config uses a window one evaluation shorter
    than the raw-curve window (99 000 for 100 000) because differencing drops
    the first point.
    """
    fn = dispersion_fn(dispersion)
    raw = as_curves(curves)
    diffs = [differences(c) for c in raw]
    window, points = window_and_points(diffs, window_size, eval_points)
    return np.array(
        [trailing_windows(d, points, window, fn) / baseline_divisor(c, baseline) for c, d in zip(raw, diffs)]
    )


def high_frequency_energy(curves: Sequence[CurveLike], thresh: float) -> np.ndarray:
    """Share of each run's spectral energy above the frequency ``thresh`` (``HighFreqEnergyWithinRuns``).

    ``sum |FFT|^2 at f > thresh / sum |FFT|^2 at f > 0`` with
    ``f = fftfreq(n, steps[1] - steps[0])``: ``thresh`` is in cycles per step
    unit, and the curve must be evenly spaced (the reference assumes it; we check).
    """
    out = []
    for c in as_curves(curves):
        if len(c) < 3:
            raise ValueError("the high-frequency energy needs a curve of at least 3 points")
        gaps = np.diff(c.steps)
        if not np.allclose(gaps, gaps[0], rtol=1e-9, atol=0.0):
            raise ValueError(
                "the high-frequency energy needs evenly spaced steps (the FFT assumes them); "
                "align the runs first (troupe_metrics.align)"
            )
        power = np.abs(np.fft.fft(c.values)) ** 2
        freqs = np.fft.fftfreq(c.values.size, gaps[0])
        total = power[freqs > 0].sum()
        if total == 0:
            raise ValueError("a constant curve has no energy above frequency 0; its high-frequency share is undefined")
        out.append(power[freqs > thresh].sum() / total)
    return np.array(out)


def _per_run_cvar(
    curves: Sequence[CurveLike],
    transform: Callable[[Curve], np.ndarray],
    alpha: float,
    baseline: str | float | None,
    tail: str,
) -> np.ndarray:
    """CVaR of ``transform(curve / baseline)`` for each run (the reference's ``_CVaR`` on one curve)."""
    out = []
    for c in as_curves(curves):
        scaled = Curve(c.steps, c.values / baseline_divisor(c, baseline))
        out.append(cvar(transform(scaled), alpha, tail))
    return np.array(out)


def short_term_risk(
    curves: Sequence[CurveLike], alpha: float = 0.05, baseline: str | float | None = None, tail: str = "lower"
) -> np.ndarray:
    """SRT: CVaR of the differences of each (baseline-normalised) curve, one value per run.

    ``tail="lower"`` is ``LowerCVaROnDiffs``, ``"upper"`` ``UpperCVaROnDiffs``.
    """
    return _per_run_cvar(curves, lambda c: differences(c).values, alpha, baseline, tail)


def long_term_risk(
    curves: Sequence[CurveLike], alpha: float = 0.05, baseline: str | float | None = None, tail: str = "upper"
) -> np.ndarray:
    """LRT: CVaR of the drawdown of each (baseline-normalised) curve, one value per run.

    ``tail="upper"`` (default) averages the worst drawdowns (``UpperCVaROnDrawdown``);
    ``tail="lower"`` is the reference example config's ``LowerCVaROnDrawdown``.
    """
    return _per_run_cvar(curves, lambda c: drawdown(c.values), alpha, baseline, tail)


def risk_of_raw_values(
    curves: Sequence[CurveLike], alpha: float = 0.05, baseline: str | float | None = None, tail: str = "lower"
) -> np.ndarray:
    """CVaR of each (baseline-normalised) curve's values (``LowerCVaROnRaw`` / ``UpperCVaROnRaw``)."""
    return _per_run_cvar(curves, lambda c: c.values, alpha, baseline, tail)


def max_drawdown(
    curves: Sequence[CurveLike], baseline: float | None = None, mean_normalize: bool = False
) -> np.ndarray:
    """The largest fall from a running peak of each run (``MaxDrawdown``).

    ``baseline`` is **subtracted** first (as the reference does); ``mean_normalize``
    then divides each curve by the absolute value of its mean.
    """
    out = []
    for c in as_curves(curves):
        values = c.values if baseline is None else c.values - float(baseline)
        if mean_normalize:
            scale = abs(values.mean())
            if scale == 0:
                raise ValueError("mean_normalize divides by |mean| of the curve, which is 0 here")
            values = values / scale
        out.append(drawdown(values).max())
    return np.array(out)


def median_performance(
    curves: Sequence[CurveLike],
    window_size: float | None = None,
    eval_points: Sequence[float] | None = None,
    baseline: float | tuple[float, float] | None = None,
) -> np.ndarray:
    """Median of the raw curve in a trailing window (``runs x points``; ``MedianPerfDuringTraining``).

    A float ``baseline`` divides the values, ``(lo, hi)`` maps them to ``(v - lo) / (hi - lo)``.
    """
    raw = as_curves(curves)
    window, points = window_and_points(raw, window_size, eval_points)
    scaled = [Curve(c.steps, band(c.values, baseline)) for c in raw]
    return np.array([trailing_windows(c, points, window, np.median) for c in scaled])


# ----------------------------------------------------------------- across runs
def dispersion_across_runs(
    curves: Sequence[CurveLike],
    eval_points: Sequence[float] | None = None,
    window_size: float | None = None,
    lowpass_thresh: float | None = None,
    baseline: str | float | None = None,
    dispersion: str = "iqr",
) -> np.ndarray:
    """DR: dispersion over runs at each eval point (``IqrAcrossRuns``, or ``"mad"``, ``"std"``).

    ``baseline="curve_range"`` divides by the median of the runs' curve ranges
    (of the unfiltered curves, as the reference).
    """
    fn = dispersion_fn(dispersion)
    raw = as_curves(curves)
    result = np.asarray(fn(across_runs(raw, eval_points, window_size, lowpass_thresh), axis=0), dtype=np.float64)
    if baseline == "curve_range":
        return result / np.median([curve_range(c) for c in raw])
    return result / baseline_divisor(raw[0], baseline)


def risk_across_runs(
    curves: Sequence[CurveLike],
    alpha: float = 0.05,
    eval_points: Sequence[float] | None = None,
    window_size: float | None = None,
    lowpass_thresh: float | None = None,
    baseline: str | float | None = None,
    tail: str = "lower",
) -> np.ndarray:
    """RR: CVaR over runs at each eval point, after dividing each run by its baseline.

    ``tail="lower"`` is ``LowerCVaROnAcross``, ``"upper"`` ``UpperCVaROnAcross``.
    """
    raw = [Curve(c.steps, c.values / baseline_divisor(c, baseline)) for c in as_curves(curves)]
    values = across_runs(raw, eval_points, window_size, lowpass_thresh)
    return np.array([cvar(values[:, k], alpha, tail) for k in range(values.shape[1])])


# ----------------------------------------------------------------- by reference name
@dataclass(frozen=True)
class ReferenceMetric:
    """One rl-reliability-metrics class: our function with the arguments that make it that class."""

    function: Callable[..., np.ndarray]
    fixed: dict
    bigger_is_better: bool
    dims: str  # the reference's result_dimensions: ATRP (runs x points), ATR (runs or sets), ATP (points)


def _entry(function, dims, bigger, **fixed) -> ReferenceMetric:
    return ReferenceMetric(function, fixed, bigger, dims)


REFERENCE: dict[str, ReferenceMetric] = {
    **{
        f"{prefix}WithinRuns": _entry(dispersion_across_time, "ATRP", False, dispersion=name)
        for prefix, name in (("Iqr", "iqr"), ("Mad", "mad"), ("Stddev", "std"))
    },
    **{
        f"{prefix}AcrossRuns": _entry(dispersion_across_runs, "ATP", False, dispersion=name)
        for prefix, name in (("Iqr", "iqr"), ("Mad", "mad"), ("Stddev", "std"))
    },
    **{
        f"{prefix}AcrossRollouts": _entry(dispersion_across_rollouts, "ATR", False, dispersion=name)
        for prefix, name in (("Iqr", "iqr"), ("Mad", "mad"), ("Stddev", "std"))
    },
    "HighFreqEnergyWithinRuns": _entry(high_frequency_energy, "ATR", False),
    "MaxDrawdown": _entry(max_drawdown, "ATR", False),
    "LowerCVaROnDiffs": _entry(short_term_risk, "ATR", True, tail="lower"),
    "UpperCVaROnDiffs": _entry(short_term_risk, "ATR", True, tail="upper"),
    "LowerCVaROnDrawdown": _entry(long_term_risk, "ATR", False, tail="lower"),
    "UpperCVaROnDrawdown": _entry(long_term_risk, "ATR", False, tail="upper"),
    "LowerCVaROnRaw": _entry(risk_of_raw_values, "ATR", True, tail="lower"),
    "UpperCVaROnRaw": _entry(risk_of_raw_values, "ATR", True, tail="upper"),
    "LowerCVaROnAcross": _entry(risk_across_runs, "ATP", True, tail="lower"),
    "UpperCVaROnAcross": _entry(risk_across_runs, "ATP", True, tail="upper"),
    "MedianPerfDuringTraining": _entry(median_performance, "ATRP", True),
    "LowerCVaRAcrossRollouts": _entry(risk_across_rollouts, "ATR", True, tail="lower"),
    "UpperCVaRAcrossRollouts": _entry(risk_across_rollouts, "ATR", True, tail="upper"),
    "MedianPerfAcrossRollouts": _entry(median_performance_across_rollouts, "ATR", True),
}


def reference_metric(name: str, **params) -> Callable[[Sequence[CurveLike]], np.ndarray]:
    """The metric the reference class ``name`` computes, with its constructor's ``params``.

    >>> iqr_across = reference_metric("IqrAcrossRuns", eval_points=[50_000], window_size=100_000)
    >>> iqr_across(curves)  # doctest: +SKIP
    """
    try:
        entry = REFERENCE[name]
    except KeyError:
        raise ValueError(f"unknown reference metric {name!r}; known: {', '.join(sorted(REFERENCE))}") from None
    return partial(entry.function, **entry.fixed, **params)


# which way is better, for rankings (the reference's ``bigger_is_better``), by function name
BIGGER_IS_BETTER = {entry.function.__name__: entry.bigger_is_better for entry in REFERENCE.values()}
BIGGER_IS_BETTER["long_term_risk"] = False

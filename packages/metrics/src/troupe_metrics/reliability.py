"""Chan et al.'s reliability metrics, as google-research/rl-reliability-metrics computes them.

Curves are :class:`~troupe_metrics.runs.Curve` objects (or ``2 x n`` arrays:
steps, values), one per run of an (algorithm, task).  Windows and eval points
are in step units, as in the reference.  Each metric has the reference's
name beside the paper's:

| paper | function | reference class | shape | better |
|---|---|---|---|---|
| Dispersion across Time (DT) | :func:`dispersion_across_time` | ``IqrWithinRuns`` | runs x eval points | smaller |
| Short-term Risk across Time (SRT) | :func:`short_term_risk` | ``LowerCVaROnDiffs`` | runs | bigger |
| Long-term Risk across Time (LRT) | :func:`long_term_risk` | ``UpperCVaROnDrawdown`` [1] | runs | smaller |
| Dispersion across Runs (DR) | :func:`dispersion_across_runs` | ``IqrAcrossRuns`` | eval points | smaller |
| Risk across Runs (RR) | :func:`risk_across_runs` | ``LowerCVaROnAcross`` | eval points | bigger |
| Dispersion across rollouts | :func:`dispersion_across_rollouts` | ``IqrAcrossRollouts`` | rollout sets | smaller |
| Risk across rollouts | :func:`risk_across_rollouts` | ``LowerCVaRAcrossRollouts`` | rollout sets | bigger |
| Median performance | :func:`median_performance` | ``MedianPerfDuringTraining`` | runs x eval points | bigger |

[1] ``tail="lower"`` gives ``LowerCVaROnDrawdown``.

Where the reference is degenerate we differ, on purpose:

* CVaR: the reference keeps ``x <= VaR`` with ``VaR`` from
  ``scipy.stats.scoreatpercentile``, whose interpolation can land one ulp
  beyond tied values and leave the tail empty (NaN).  We also keep values
  within ``1e-12`` (relative) of the VaR, so tied values give their value.
* ``baseline="curve_range"`` on a run whose range is 0 (it never rises above
  its first value) leaves that run unnormalised instead of dividing by 0.
* LRT: the reference's ``LowerCVaROnDrawdown`` (named by its example config)
  is 0 for almost every run, since the drawdown is 0 at every running peak;
  the informative tail is the upper one, our default (``tail="upper"``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import signal, stats

from troupe_metrics.runs import Curve

CurveLike = Curve | np.ndarray


def _as_curves(curves: Sequence[CurveLike]) -> list[Curve]:
    out = []
    for c in curves:
        if isinstance(c, Curve):
            out.append(c)
        else:
            arr = np.asarray(c, dtype=np.float64)
            if arr.ndim != 2 or arr.shape[0] != 2:
                raise ValueError(f"a curve must be a Curve or a 2 x n array (steps, values), got shape {arr.shape}")
            out.append(Curve(arr[0], arr[1]))
    if not out:
        raise ValueError("no curves given")
    for c in out:
        if np.isnan(c.values).any():
            raise ValueError("a curve holds NaN values; drop them first (the readers drop unlogged points)")
    return out


# ----------------------------------------------------------------- helpers
def differences(curve: Curve) -> Curve:
    """``dy/dt`` between consecutive points, at the later step (the reference's detrending)."""
    if len(curve) < 2:
        raise ValueError("differencing needs a curve of at least 2 points")
    return Curve(curve.steps[1:], np.diff(curve.values) / np.diff(curve.steps))


def curve_range(curve: Curve) -> float:
    """95th percentile minus the **first** value (the reference's ``curve_range`` baseline)."""
    return float(np.percentile(curve.values, 95) - curve.values[0])


def drawdown(values: np.ndarray) -> np.ndarray:
    return np.maximum.accumulate(values) - values


def cvar(values: np.ndarray, alpha: float = 0.05, tail: str = "lower") -> float:
    """Mean of the ``alpha`` tail: values at or below the ``100 alpha`` percentile.

    ``tail="upper"``: values at or above the ``100 (1 - alpha)`` percentile.
    """
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    if x.size == 0:
        raise ValueError("CVaR of no values")
    if not 0 < alpha <= 1:
        raise ValueError(f"alpha must lie in (0, 1], got {alpha}")
    if tail == "lower":
        var = stats.scoreatpercentile(x, 100 * alpha)
        kept = x[(x <= var) | np.isclose(x, var, rtol=1e-12, atol=0.0)]
    elif tail == "upper":
        var = stats.scoreatpercentile(x, 100 * (1 - alpha))
        kept = x[(x >= var) | np.isclose(x, var, rtol=1e-12, atol=0.0)]
    else:
        raise ValueError(f"tail must be 'lower' or 'upper', got {tail!r}")
    return float(kept.mean())


def iqr(values: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """75th minus 25th percentile, linear interpolation (``scipy.stats.iqr``'s default, at numpy's speed)."""
    q75, q25 = np.percentile(values, [75, 25], axis=axis)
    return q75 - q25


def lowpass_filter(curve: Curve, threshold: float) -> Curve:
    """8th-order Butterworth run forward and backward (the reference's ``lowpass_filter``).

    ``threshold`` is the cut-off as a fraction of the Nyquist frequency, per sample.
    """
    b, a = signal.butter(8, threshold)
    y = curve.values
    return Curve(curve.steps, signal.filtfilt(b, a, y, padlen=min(len(y) - 1, 3 * max(len(a), len(b)))))


def _baseline(curve: Curve, baseline: str | float | None) -> float:
    if baseline is None:
        return 1.0
    if baseline == "curve_range":
        # a run that never rises above its first value has no range; the reference divides by 0
        # (inf/NaN), we leave such a run unnormalised
        value = curve_range(curve)
        return value if abs(value) > 1e-12 else 1.0
    if isinstance(baseline, (int, float)):
        return float(baseline)
    raise ValueError(f"baseline must be None, 'curve_range' or a number, got {baseline!r}")


def valid_eval_points(curves: Sequence[Curve], window: float) -> np.ndarray:
    """Steps present in every curve, from ``min(common) + window - 1`` on."""
    common = curves[0].steps
    for c in curves[1:]:
        common = np.intersect1d(common, c.steps)
    if common.size == 0:
        raise ValueError("the curves share no step; give eval_points and a window_size")
    return common[common >= common.min() + window - 1]


def _trailing_windows(curve: Curve, eval_points: np.ndarray, window: float, fn) -> np.ndarray:
    out = np.empty(len(eval_points))
    for k, e in enumerate(eval_points):
        inside = (curve.steps >= e - window + 1) & (curve.steps <= e)
        if not inside.any():
            raise ValueError(
                f"no step of the curve lies in the window of size {window:g} ending at eval point {e:g}; "
                "use a larger window_size or eval points within the curve"
            )
        out[k] = fn(curve.values[inside])
    return out


def across_runs(
    curves: Sequence[Curve], eval_points: Sequence[float] | None, window: float | None, lowpass: float | None
) -> np.ndarray:
    """``runs x eval points`` values for across-run metrics (the reference's ``across_runs_preprocess``).

    Without eval points: all common steps.  With a window: each curve's nearest
    step to each eval point (ties to the earlier), which must be closer than
    ``window / 2``; without one: the value exactly at the eval point.
    """
    if eval_points is None:
        eval_points, window = valid_eval_points(curves, 1), None
    eval_points = np.asarray(eval_points, dtype=np.float64)
    if lowpass is not None:
        curves = [lowpass_filter(c, lowpass) for c in curves]
    out = np.empty((len(curves), eval_points.size))
    for i, c in enumerate(curves):
        for k, e in enumerate(eval_points):
            if window is None:
                hit = np.flatnonzero(c.steps == e)
                if not hit.size:
                    raise ValueError(
                        f"run {i} has no value at eval point {e:g}; give a window_size to use the nearest step"
                    )
                out[i, k] = c.values[hit[0]]
            else:
                j = int(np.argmin(np.abs(c.steps - e)))
                if abs(c.steps[j] - e) >= window / 2:
                    raise ValueError(f"run {i} has no step within {window / 2:g} of eval point {e:g}")
                out[i, k] = c.values[j]
    return out


# ----------------------------------------------------------------- online metrics
def dispersion_across_time(
    curves: Sequence[CurveLike],
    window_size: float | None = None,
    eval_points: Sequence[float] | None = None,
    baseline: str | float | None = None,
) -> np.ndarray:
    """DT: IQR of the differenced curve in a trailing window at each eval point (``runs x points``).

    ``window_size=None`` spans all the steps the (differenced) curves share, so
    there is one value, at the last shared step; ``eval_points=None`` takes every
    shared step with a full window before it.  ``baseline="curve_range"`` divides
    by each run's ``curve_range`` of the raw curve.
    The reference's example config uses a window one evaluation shorter than the
    raw-curve window (99 000 for 100 000) because differencing drops the first point.
    """
    raw = _as_curves(curves)
    diffs = [differences(c) for c in raw]
    window, points = _window_and_points(diffs, window_size, eval_points)
    return np.array([_trailing_windows(d, points, window, iqr) / _baseline(c, baseline) for c, d in zip(raw, diffs)])


def _window_and_points(
    curves: Sequence[Curve], window_size: float | None, eval_points: Sequence[float] | None
) -> tuple[float, np.ndarray]:
    """The reference's defaults: no window spans the steps all curves share; no eval points
    means every shared step with a full window before it (so without a window, the last one)."""
    if window_size is None:
        common = valid_eval_points(curves, 1)
        window_size = float(common[-1] - common[0] + 1)
    if eval_points is None:
        return window_size, valid_eval_points(curves, window_size)
    return window_size, np.asarray(eval_points, dtype=np.float64)


def short_term_risk(
    curves: Sequence[CurveLike], alpha: float = 0.05, baseline: str | float | None = None
) -> np.ndarray:
    """SRT: lower CVaR of the differences of each (baseline-normalised) curve, one value per run."""
    out = []
    for c in _as_curves(curves):
        scaled = Curve(c.steps, c.values / _baseline(c, baseline))
        out.append(cvar(differences(scaled).values, alpha, "lower"))
    return np.array(out)


def long_term_risk(
    curves: Sequence[CurveLike], alpha: float = 0.05, baseline: str | float | None = None, tail: str = "upper"
) -> np.ndarray:
    """LRT: CVaR of the drawdown of each (baseline-normalised) curve, one value per run.

    ``tail="upper"`` (default) averages the worst drawdowns (``UpperCVaROnDrawdown``);
    ``tail="lower"`` is the reference example config's ``LowerCVaROnDrawdown``.
    """
    return np.array([cvar(drawdown(c.values / _baseline(c, baseline)), alpha, tail) for c in _as_curves(curves)])


def dispersion_across_runs(
    curves: Sequence[CurveLike],
    eval_points: Sequence[float] | None = None,
    window_size: float | None = None,
    lowpass_thresh: float | None = None,
    baseline: str | float | None = None,
) -> np.ndarray:
    """DR: IQR over runs at each eval point; ``"curve_range"`` divides by the runs' median curve range."""
    raw = _as_curves(curves)
    values = across_runs(raw, eval_points, window_size, lowpass_thresh)
    result = iqr(values, axis=0)
    if baseline == "curve_range":
        result = result / np.median([curve_range(c) for c in raw])
    elif baseline is not None:
        result = result / _baseline(raw[0], baseline)
    return result


def risk_across_runs(
    curves: Sequence[CurveLike],
    alpha: float = 0.05,
    eval_points: Sequence[float] | None = None,
    window_size: float | None = None,
    lowpass_thresh: float | None = None,
    baseline: str | float | None = None,
) -> np.ndarray:
    """RR: lower CVaR over runs at each eval point, after dividing each run by its baseline."""
    raw = [Curve(c.steps, c.values / _baseline(c, baseline)) for c in _as_curves(curves)]
    values = across_runs(raw, eval_points, window_size, lowpass_thresh)
    return np.array([cvar(values[:, k], alpha, "lower") for k in range(values.shape[1])])


def median_performance(
    curves: Sequence[CurveLike],
    window_size: float | None = None,
    eval_points: Sequence[float] | None = None,
    baseline: float | tuple[float, float] | None = None,
) -> np.ndarray:
    """Median of the raw curve in a trailing window (``runs x points``).

    A float ``baseline`` divides the values, ``(lo, hi)`` maps them to ``(v - lo) / (hi - lo)``.
    """
    scaled = []
    for c in _as_curves(curves):
        values = c.values
        if isinstance(baseline, tuple):
            lo, hi = baseline
            values = (values - lo) / (hi - lo)
        elif baseline is not None:
            values = values / baseline
        scaled.append(Curve(c.steps, values))
    window, points = _window_and_points(scaled, window_size, eval_points)
    return np.array([_trailing_windows(c, points, window, np.median) for c in scaled])


# ----------------------------------------------------------------- offline metrics (fixed policy)
def _returns(rollouts: np.ndarray) -> np.ndarray:
    """A rollout set as 1-D returns (the reference's ``2 x n`` layout, index then returns, too)."""
    r = np.asarray(rollouts, dtype=np.float64)
    if r.ndim == 2 and r.shape[0] == 2:
        r = r[1]
    if r.ndim != 1 or r.size == 0:
        raise ValueError(f"a rollout set must be returns (n,) or a 2 x n array (index, returns), got shape {r.shape}")
    return r


def dispersion_across_rollouts(rollout_sets: Sequence[np.ndarray], baseline: str | float | None = None) -> np.ndarray:
    """IQR of the returns in each rollout set; ``"median_perf"`` divides by the set's median."""
    out = []
    for returns in rollout_sets:
        r = _returns(returns)
        value = iqr(r)
        if baseline == "median_perf":
            value /= np.median(r)
        elif baseline is not None:
            value /= float(baseline)
        out.append(value)
    return np.array(out)


def risk_across_rollouts(
    rollout_sets: Sequence[np.ndarray], alpha: float = 0.05, baseline: str | float | None = None, tail: str = "lower"
) -> np.ndarray:
    """CVaR (lower by default) of the returns in each rollout set, after dividing by the baseline."""
    out = []
    for returns in rollout_sets:
        r = _returns(returns)
        if baseline == "median_perf":
            r = r / np.median(r)
        elif baseline is not None:
            r = r / float(baseline)
        out.append(cvar(r, alpha, tail))
    return np.array(out)


# which way is better, for rankings (the reference's ``bigger_is_better``)
BIGGER_IS_BETTER = {
    "dispersion_across_time": False,
    "short_term_risk": True,
    "long_term_risk": False,
    "dispersion_across_runs": False,
    "risk_across_runs": True,
    "median_performance": True,
    "dispersion_across_rollouts": False,
    "risk_across_rollouts": True,
}

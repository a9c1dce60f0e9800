"""The preprocessing of Chan et al.'s metrics (rl-reliability-metrics' ``metric_utils``), in our own code.

Dispersions, CVaR, detrending, drawdown, the ``curve_range`` baseline, the
low-pass filter and the eval-point windows that :mod:`troupe_metrics.reliability`
builds its metrics from.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy import signal, stats

from troupe_metrics.runs import Curve

CurveLike = Curve | np.ndarray


def as_curves(curves: Sequence[CurveLike]) -> list[Curve]:
    """Curves from :class:`Curve` objects or the reference's ``2 x n`` arrays; NaN values are refused."""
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


# ----------------------------------------------------------------- dispersions
def iqr(values: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """75th minus 25th percentile, linear interpolation (``scipy.stats.iqr``'s default, at numpy's speed)."""
    q75, q25 = np.percentile(values, [75, 25], axis=axis)
    return q75 - q25


def mad(values: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Median absolute deviation ``median(|x - median(x)|)``, unscaled (no 1.4826), as the reference."""
    x = np.asarray(values, dtype=np.float64)
    return np.median(np.abs(x - np.median(x, axis=axis, keepdims=True)), axis=axis)


def std(values: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Sample standard deviation (``ddof=1``), as the reference's ``Stddev*`` metrics."""
    return np.std(values, axis=axis, ddof=1)


# the ``dispersion=`` choices of the DT, DR and rollout metrics (reference: Iqr*, Mad*, Stddev*)
DISPERSIONS: dict[str, Callable[..., np.ndarray | float]] = {"iqr": iqr, "mad": mad, "std": std}


def dispersion_fn(name: str) -> Callable[..., np.ndarray | float]:
    try:
        return DISPERSIONS[name]
    except KeyError:
        raise ValueError(f"dispersion must be one of {sorted(DISPERSIONS)}, got {name!r}") from None


# ----------------------------------------------------------------- curve transforms
def differences(curve: Curve) -> Curve:
    """``dy/dt`` between consecutive points, at the later step (the reference's detrending)."""
    if len(curve) < 2:
        raise ValueError("differencing needs a curve of at least 2 points")
    return Curve(curve.steps[1:], np.diff(curve.values) / np.diff(curve.steps))


def curve_range(curve: Curve) -> float:
    """95th percentile minus the **first** value (the reference's ``curve_range`` baseline)."""
    return float(np.percentile(curve.values, 95) - curve.values[0])


def drawdown(values: np.ndarray) -> np.ndarray:
    """The fall from the running peak at each point (``>= 0``)."""
    return np.maximum.accumulate(values) - values


def cvar(values: np.ndarray, alpha: float = 0.05, tail: str = "lower") -> float:
    """Mean of the ``alpha`` tail: values at or below the ``100 alpha`` percentile.

    ``tail="upper"``: values at or above the ``100 (1 - alpha)`` percentile.
    Values within ``1e-12`` (relative) of the percentile count as in the tail,
    so that tied values never leave it empty (the reference returns NaN there).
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


def lowpass_filter(curve: Curve, threshold: float) -> Curve:
    """8th-order Butterworth low-pass run forward and backward, in second-order sections.

    ``threshold`` is the cut-off as a fraction of the Nyquist frequency, per
    sample; the padding is the reference's (``min(n - 1, 27)`` points, odd
    extension).  The reference (``butter(8, thr)`` + ``filtfilt``) uses the
    transfer-function form, whose coefficients at ``thr = 0.01`` are so
    ill-conditioned (the initial-state solve has a condition number near 1e16)
    that its result depends on the BLAS numpy was built with; the
    second-order sections give the same numbers on every build, equal to the
    exact filter to about 1e-12 (the tests check this against a 50-digit
    computation).  They differ from the reference's transfer-function result
    by as much as its own build-to-build spread.
    """
    if not 0 < threshold < 1:
        raise ValueError(f"the low-pass threshold is a fraction of the Nyquist frequency in (0, 1), got {threshold}")
    sos = signal.butter(8, threshold, output="sos")
    y = curve.values
    padlen = min(len(y) - 1, 3 * 9)  # the reference's 3 * max(len(a), len(b)) for order 8
    return Curve(curve.steps, signal.sosfiltfilt(sos, y, padlen=padlen))


# ----------------------------------------------------------------- baselines
def baseline_divisor(curve: Curve, baseline: str | float | None) -> float:
    """What a curve is divided by: 1, its ``curve_range`` (1 where that is 0), or the number given."""
    if baseline is None:
        return 1.0
    if baseline == "curve_range":
        # a run that never rises above its first value has no range; the reference divides by 0
        # (inf/NaN), we leave such a run unnormalised
        value = curve_range(curve)
        return value if abs(value) > 1e-12 else 1.0
    if isinstance(baseline, (int, float)) and not isinstance(baseline, bool):
        return float(baseline)
    raise ValueError(f"baseline must be None, 'curve_range' or a number, got {baseline!r}")


def band(values: np.ndarray, baseline: float | tuple[float, float] | None) -> np.ndarray:
    """``values / b`` for a number, ``(values - lo) / (hi - lo)`` for ``(lo, hi)`` (the reference's MedianPerf)."""
    if baseline is None:
        return values
    if isinstance(baseline, tuple):
        if len(baseline) != 2:
            raise ValueError(f"a band baseline is (low, high), got {baseline!r}")
        lo, hi = baseline
        if hi == lo:
            raise ValueError(f"the band baseline {baseline!r} has high == low; give two different values")
        return (values - lo) / (hi - lo)
    return values / float(baseline)


# ----------------------------------------------------------------- eval points and windows
def valid_eval_points(curves: Sequence[Curve], window: float) -> np.ndarray:
    """Steps present in every curve, from ``min(common) + window - 1`` on."""
    common = curves[0].steps
    for c in curves[1:]:
        common = np.intersect1d(common, c.steps)
    if common.size == 0:
        raise ValueError("the curves share no step; give eval_points and a window_size")
    return common[common >= common.min() + window - 1]


def window_and_points(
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


def trailing_windows(curve: Curve, eval_points: np.ndarray, window: float, fn) -> np.ndarray:
    """``fn`` of the values with ``e - window + 1 <= step <= e``, for each eval point ``e``."""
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

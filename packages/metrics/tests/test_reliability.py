"""Reliability metrics on synthetic curves whose values are known in closed form."""

import numpy as np
import pytest
from scipy import signal

from troupe_metrics import Curve
from troupe_metrics import reliability as rel


def curve(values, steps=None):
    values = np.asarray(values, dtype=float)
    return Curve(np.arange(len(values), dtype=float) if steps is None else steps, values)


# ------------------------------------------------------------------ helpers
def test_differences_divide_by_the_step_gap():
    d = rel.differences(Curve([0, 10, 30], [0, 5, 25]))
    np.testing.assert_array_equal(d.steps, [10, 30])
    np.testing.assert_array_equal(d.values, [0.5, 1.0])


def test_curve_range_uses_the_first_value_not_the_minimum():
    c = curve([5, 0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20])
    assert rel.curve_range(c) == pytest.approx(np.percentile(c.values, 95) - 5)


def test_cvar_tails_and_ties():
    x = np.arange(100.0)
    # 5th percentile = 4.95 (linear interpolation): the tail is 0..4
    assert rel.cvar(x, 0.05, "lower") == pytest.approx(2.0)
    assert rel.cvar(x, 0.05, "upper") == pytest.approx(97.0)  # 95th percentile 94.05 -> 95..99
    assert rel.cvar(x, 0.10, "lower") == pytest.approx(4.5)  # 9.9 -> 0..9
    tied = np.full(7, 0.1 + 0.2)  # interpolation between equal values must not empty the tail
    assert rel.cvar(tied, 0.05) == pytest.approx(0.3)
    with pytest.raises(ValueError, match="tail must be"):
        rel.cvar(x, 0.05, "middle")


def test_drawdown():
    np.testing.assert_array_equal(rel.drawdown(np.array([0, 10, 5, 10, 0])), [0, 0, 5, 0, 10])


# ----------------------------------------------------------------------- DT
def test_dt_of_a_straight_line_is_zero_and_of_a_zigzag_its_iqr():
    assert np.all(rel.dispersion_across_time([curve(np.arange(20) * 3.0)], window_size=5) == 0)
    zigzag = curve([0, 1, 0, 1, 0, 1, 0, 1, 0, 1])  # diffs alternate +1, -1
    np.testing.assert_allclose(rel.dispersion_across_time([zigzag]), [[2.0]])  # whole run: IQR of +-1 = 2


def test_dt_trailing_window_edges():
    # diffs at steps 1..10 are 1, 2, ..., 10 (values are triangular numbers)
    values = np.cumsum(np.arange(11.0))
    c = curve(values)
    # a window of 3 steps ending at 5 holds the diffs at steps 3, 4, 5 (values 3, 4, 5): IQR 1
    np.testing.assert_allclose(rel.dispersion_across_time([c], window_size=3, eval_points=[5]), [[1.0]])
    # window 4 ending at 5: diffs 2..5 -> IQR of [2,3,4,5] = 1.5
    np.testing.assert_allclose(rel.dispersion_across_time([c], window_size=4, eval_points=[5]), [[1.5]])
    # default eval points: every step from the first full window on
    dt = rel.dispersion_across_time([c], window_size=3)
    assert dt.shape == (1, 8)  # diff steps 3..10
    with pytest.raises(ValueError, match="no step of the curve lies in the window"):
        rel.dispersion_across_time([Curve([0, 10, 20], [0, 1, 2])], window_size=5, eval_points=[15])


def test_dt_curve_range_baseline():
    values = np.array([0.0, 1, 0, 1, 0, 1, 0, 1, 0, 1])
    base = np.percentile(values, 95) - values[0]
    np.testing.assert_allclose(rel.dispersion_across_time([curve(values)], baseline="curve_range"), [[2.0 / base]])
    flat = curve(np.zeros(6))  # no range: left unnormalised instead of dividing by zero
    np.testing.assert_allclose(rel.dispersion_across_time([flat], baseline="curve_range"), [[0.0]])


# ---------------------------------------------------------------- SRT, LRT
def test_srt_is_the_lower_cvar_of_the_diffs():
    values = np.concatenate([np.arange(20.0), [0.0], np.arange(20.0)])  # one drop of 19, then a flat step
    srt = rel.short_term_risk([curve(values)], alpha=0.05)
    # 39 diffs, sorted -19, 0, 1 x 37; the 5th percentile is 0 + 0.9 * (1 - 0) = 0.9 -> tail {-19, 0}
    assert srt[0] == pytest.approx(rel.cvar(np.diff(values), 0.05)) == pytest.approx(-9.5)


def test_srt_divides_by_the_curve_range_before_differencing():
    c = curve(np.concatenate([np.arange(20.0), [0.0], np.arange(20.0)]))
    base = rel.curve_range(c)
    assert rel.short_term_risk([c], baseline="curve_range")[0] == pytest.approx(-9.5 / base)


def test_lrt_upper_tail_is_the_worst_drawdown():
    c = curve([0, 10, 5, 10, 0])  # drawdown 0, 0, 5, 0, 10
    assert rel.long_term_risk([c])[0] == pytest.approx(10.0)  # 95th percentile 9 -> {10}
    assert rel.long_term_risk([c], tail="lower")[0] == 0.0  # the reference's degenerate tail


# ------------------------------------------------------------------- DR, RR
def test_dr_iqr_over_runs_at_each_point():
    runs = [curve([0, 1, 2]), curve([0, 2, 4]), curve([0, 3, 6]), curve([0, 4, 8])]
    np.testing.assert_allclose(rel.dispersion_across_runs(runs), [0, 1.5, 3.0])


def test_dr_nearest_step_within_half_a_window():
    a = Curve([0, 100, 200], [0, 1, 2])
    b = Curve([2, 103, 198], [0, 3, 6])
    np.testing.assert_allclose(rel.dispersion_across_runs([a, b], eval_points=[100], window_size=10), [1.0])
    with pytest.raises(ValueError, match="no step within 2 of eval point 100"):
        rel.dispersion_across_runs([a, b], eval_points=[100], window_size=4)
    with pytest.raises(ValueError, match="no value at eval point 100"):
        rel.dispersion_across_runs([a, b], eval_points=[100])


def test_dr_curve_range_baseline_is_the_median_range():
    runs = [curve([0, 1, 2]), curve([0, 2, 4]), curve([0, 3, 6])]
    ranges = [rel.curve_range(c) for c in runs]
    np.testing.assert_allclose(
        rel.dispersion_across_runs(runs, baseline="curve_range"), rel.dispersion_across_runs(runs) / np.median(ranges)
    )


def test_rr_lower_cvar_over_runs():
    runs = [curve([k, 2 * k]) for k in range(20)]
    rr = rel.risk_across_runs(runs, alpha=0.05)
    # per point the runs are 0..19 (x1 and x2); 5th percentile 0.95 -> {0}
    np.testing.assert_allclose(rr, [0.0, 0.0])
    rr10 = rel.risk_across_runs(runs, alpha=0.1)
    np.testing.assert_allclose(rr10, [0.5, 1.0])  # 10th percentile 1.9 -> {0, 1}


def test_lowpass_matches_scipy_filtfilt():
    y = np.sin(np.linspace(0, 20, 50)) + np.random.default_rng(0).normal(0, 0.3, 50)
    b, a = signal.butter(8, 0.2)
    expected = signal.filtfilt(b, a, y, padlen=min(49, 3 * 9))
    np.testing.assert_allclose(rel.lowpass_filter(curve(y), 0.2).values, expected)
    dr = rel.dispersion_across_runs([curve(y), curve(2 * y)], lowpass_thresh=0.2)
    np.testing.assert_allclose(dr, 0.5 * np.abs(expected))


def test_median_performance_windows_and_band():
    c = curve(np.arange(10.0))
    np.testing.assert_allclose(rel.median_performance([c], window_size=3, eval_points=[5, 9]), [[4.0, 8.0]])
    np.testing.assert_allclose(rel.median_performance([c], window_size=3, eval_points=[9], baseline=(0, 10)), [[0.8]])


# ------------------------------------------------------------- offline
def test_rollout_metrics():
    sets = [np.arange(1.0, 101.0), np.full(10, 4.0)]
    np.testing.assert_allclose(rel.dispersion_across_rollouts(sets), [49.5, 0.0])
    np.testing.assert_allclose(rel.dispersion_across_rollouts(sets, baseline="median_perf"), [49.5 / 50.5, 0.0])
    np.testing.assert_allclose(rel.risk_across_rollouts(sets), [3.0, 4.0])  # 5th pct of 1..100 = 5.95 -> 1..5


def test_bad_curves_are_rejected():
    with pytest.raises(ValueError, match="2 x n array"):
        rel.short_term_risk([np.zeros(5)])
    with pytest.raises(ValueError, match="NaN"):
        rel.short_term_risk([curve([0.0, np.nan, 1.0])])
    with pytest.raises(ValueError, match="no curves"):
        rel.long_term_risk([])

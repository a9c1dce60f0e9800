"""Reliability metrics on synthetic curves whose values are known in closed form."""

import json
from decimal import Decimal, getcontext
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from troupe_metrics import Curve
from troupe_metrics import reliability as rel

DATA = Path(__file__).parent / "data" / "reference"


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


def _exact_lowpass(values: np.ndarray, threshold: float) -> np.ndarray:
    """The reference's forward-backward Butterworth filter, in 50-digit decimal arithmetic.

    Odd extension by ``min(n - 1, 27)`` points, each second-order section started in its steady
    state for the first value (``sosfilt_zi``), run forward, then backward from the last value.
    """
    getcontext().prec = 50
    sos = [[Decimal(float(c)) for c in row] for row in signal.butter(8, threshold, output="sos")]

    def run(x: list[Decimal]) -> list[Decimal]:
        scale, first = Decimal(1), x[0]  # every section starts in its steady state for the input's first value
        for b0, b1, b2, _, a1, a2 in sos:
            det = (1 + a1) + a2  # (I - A^T) z = B for the section's companion matrix A
            z0 = ((b1 - a1 * b0) + (b2 - a2 * b0)) / det
            z1 = ((1 + a1) * (b2 - a2 * b0) - a2 * (b1 - a1 * b0)) / det
            z0, z1 = scale * z0 * first, scale * z1 * first
            scale *= (b0 + b1 + b2) / (1 + a1 + a2)
            out = []
            for v in x:
                y = b0 * v + z0
                z0, z1 = b1 * v - a1 * y + z1, b2 * v - a2 * y
                out.append(y)
            x = out
        return x

    x = [Decimal(float(v)) for v in values]
    pad = min(len(x) - 1, 27)
    ext = [2 * x[0] - x[k] for k in range(pad, 0, -1)] + x + [2 * x[-1] - x[-2 - k] for k in range(pad)]
    back = run(run(ext)[::-1])[::-1]
    return np.array([float(v) for v in back[pad:-pad]])


@pytest.mark.parametrize("threshold, n", [(0.01, 200), (0.2, 50), (0.05, 12)])
def test_lowpass_is_the_exact_filter(threshold, n):
    """Second-order sections give the filter's exact result to ~1e-13, where the transfer function
    of butter(8, 0.01) is off by ~5e-3 on such a curve (and by a different amount on each numpy build)."""
    rng = np.random.default_rng(0)
    y = np.cumsum(rng.normal(0.01, 0.1, n))
    exact = _exact_lowpass(y, threshold)
    np.testing.assert_allclose(rel.lowpass_filter(curve(y), threshold).values, exact, rtol=0, atol=1e-11)
    dr = rel.dispersion_across_runs([curve(y), curve(2 * y)], lowpass_thresh=threshold)
    np.testing.assert_allclose(dr, 0.5 * np.abs(exact), rtol=0, atol=1e-11)


def test_lowpass_refuses_a_threshold_outside_nyquist():
    with pytest.raises(ValueError, match=r"fraction of the Nyquist frequency in \(0, 1\)"):
        rel.lowpass_filter(curve(np.arange(10.0)), 1.5)


def test_lowpass_results_are_the_same_on_every_numpy_build():
    """``data/reference/lowpass.json``: our low-passed DR and RR under numpy 1.26 and numpy 2.4, which were
    equal to the last bit (the reference's transfer-function form differs between them by up to 14 %)."""
    fixture = json.loads((DATA / "lowpass.json").read_text())
    assert len({b["numpy"].split(".")[0] for b in fixture["builds"]}) == 2  # a numpy 1 and a numpy 2 build
    with np.load(DATA / "dataset.npz") as data:
        steps, values = data["steps"], data["values"]
    points = fixture["eval_points"]
    for key, expected in fixture["sos"].items():
        a, t = map(int, key.split("/"))
        runs = [Curve(steps, v) for v in values[a, t]]
        dr = rel.dispersion_across_runs(runs, points, 100_000, 0.01, "curve_range")
        rr = rel.risk_across_runs(runs, 0.05, points, 100_000, 0.01, "curve_range")
        np.testing.assert_allclose(dr, expected["IqrAcrossRuns"], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(rr, expected["LowerCVaROnAcross"], rtol=1e-12, atol=1e-15)
    for key, expected in fixture["curves"].items():
        a, t, r = map(int, key.split("/"))
        np.testing.assert_allclose(rel.lowpass_filter(Curve(steps, values[a, t, r]), 0.01).values, expected, atol=1e-14)


def test_median_performance_windows_and_band():
    c = curve(np.arange(10.0))
    np.testing.assert_allclose(rel.median_performance([c], window_size=3, eval_points=[5, 9]), [[4.0, 8.0]])
    np.testing.assert_allclose(rel.median_performance([c], window_size=3, eval_points=[9], baseline=(0, 10)), [[0.8]])


# ------------------------------------------- the rest of the reference's set
def test_mad_and_std_dispersions():
    x = np.array([1.0, 2.0, 3.0, 4.0, 100.0])
    assert rel.mad(x) == 1.0  # median 3, deviations 2, 1, 0, 1, 97: unscaled
    assert rel.std(x) == pytest.approx(np.std(x, ddof=1))
    triangular = curve(np.cumsum(np.arange(11.0)))  # diffs 1..10: MAD 2.5 (|x - 5.5| = 0.5, 0.5, 1.5, ...)
    np.testing.assert_allclose(rel.dispersion_across_time([triangular], dispersion="mad"), [[2.5]])
    np.testing.assert_allclose(
        rel.dispersion_across_time([triangular], dispersion="std"), [[np.std(np.arange(1.0, 11.0), ddof=1)]]
    )
    runs = [curve([0, 1, 2]), curve([0, 2, 4]), curve([0, 3, 6]), curve([0, 4, 8])]
    np.testing.assert_allclose(rel.dispersion_across_runs(runs, dispersion="mad"), [0, 1.0, 2.0])
    np.testing.assert_allclose(rel.dispersion_across_rollouts([x], dispersion="mad"), [1.0])
    with pytest.raises(ValueError, match=r"dispersion must be one of \['iqr', 'mad', 'std'\]"):
        rel.dispersion_across_runs(runs, dispersion="range")


def test_max_drawdown_subtracts_its_baseline_and_can_normalise_by_the_mean():
    c = curve([0.0, 10, 5, 10, 0])
    assert rel.max_drawdown([c])[0] == 10.0
    assert rel.max_drawdown([c], baseline=-5.0)[0] == 10.0  # subtracting moves no drawdown
    # minus the baseline -5: 5, 15, 10, 15, 5 with mean 10: drawdown 10 / 10
    assert rel.max_drawdown([c], baseline=-5.0, mean_normalize=True)[0] == pytest.approx(1.0)


def test_high_frequency_energy():
    steps = np.arange(64) * 10.0
    slow = Curve(steps, np.sin(2 * np.pi * steps / 640))  # one cycle: frequency 1/640 per step
    fast = Curve(steps, np.sin(2 * np.pi * steps / 40))  # 16 cycles: 1/40 per step
    np.testing.assert_allclose(rel.high_frequency_energy([slow, fast], thresh=1 / 100), [0.0, 1.0], atol=1e-12)
    with pytest.raises(ValueError, match="evenly spaced steps"):
        rel.high_frequency_energy([Curve([0, 1, 3, 4], [0, 1, 0, 1])], thresh=0.1)


def test_upper_tails_and_raw_values():
    values = np.arange(100.0)
    assert rel.risk_of_raw_values([curve(values)])[0] == pytest.approx(2.0)  # 5th percentile 4.95 -> 0..4
    assert rel.risk_of_raw_values([curve(values)], tail="upper")[0] == pytest.approx(97.0)
    assert rel.short_term_risk([curve(np.cumsum(values))], tail="upper")[0] == pytest.approx(97.0)  # diffs 1..99
    runs = [curve([k, 2 * k]) for k in range(20)]
    np.testing.assert_allclose(rel.risk_across_runs(runs, alpha=0.1, tail="upper"), [18.5, 37.0])  # 90th pct 17.1


def test_reference_metric_by_name():
    runs = [curve([0, 1, 2]), curve([0, 2, 4]), curve([0, 3, 6]), curve([0, 4, 8])]
    np.testing.assert_allclose(
        rel.reference_metric("MadAcrossRuns")(runs), rel.dispersion_across_runs(runs, dispersion="mad")
    )
    assert rel.REFERENCE["UpperCVaROnDiffs"].bigger_is_better and not rel.REFERENCE["MaxDrawdown"].bigger_is_better
    with pytest.raises(ValueError, match="unknown reference metric 'IqrAcrossTime'"):
        rel.reference_metric("IqrAcrossTime")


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

"""Our metrics on the inputs of rl-reliability-metrics' own unit tests give its expected values.

The cases (curves, parameters, expected results) are those of the reference's
``metrics_online_test.py``; where the reference is degenerate (a zero
``curve_range`` gives NaN there) the case is left out and tested in
``test_reliability.py`` instead.
"""

import numpy as np
import pytest

from troupe_metrics import reliability as rel

ACROSS = [np.array([[-1, 0, 1], [1.0, 1.0, 1.0]]), np.array([[-1, 0, 1, 2], [2.0, 3.0, 4.0, 5.0]])]
WITHIN = [
    np.array([[5, 7, 9], [1, 1, 1]]),
    np.array([[5, 7, 9, 11], [2, 3, 4, 5]]),
    np.array([[5, 7, 9, 10], [5, 4, 2, 1]]),
]
SHORT_AND_LONG = [np.array([range(3), [3, 6, 9]]), np.array([range(2), [7.5, 7.7]])]
CVAR = [np.array([[1, 2, 4, 5], [1, 2, 3, 4]]), np.array([range(4), [0.3, 0.1, -0.5, 1]])]


@pytest.mark.parametrize("baseline, expected", [(None, [1, 1.5]), (2, [0.5, 0.75])])
def test_iqr_across_runs(baseline, expected):
    np.testing.assert_allclose(rel.dispersion_across_runs(ACROSS, eval_points=[0, 1], baseline=baseline), expected)


@pytest.mark.parametrize(
    "eval_points, window, baseline, expected",
    [
        ([9], 3, None, [[0.0], [0.0], [0.25]]),
        ([9], 3, 0.5, [[0.0], [0.0], [0.5]]),
        (None, None, None, [[0.0], [0.0], [0.25]]),
        (None, None, 2, [[0.0], [0.0], [0.125]]),
    ],
)
def test_iqr_within_runs(eval_points, window, baseline, expected):
    result = rel.dispersion_across_time(WITHIN, window_size=window, eval_points=eval_points, baseline=baseline)
    np.testing.assert_allclose(result, expected)


@pytest.mark.parametrize(
    "metric, alpha, baseline, expected",
    [
        ("diffs", 0.51, None, [0.8333333, -0.4]),
        ("diffs", 0.49, 1, [0.5, -0.6]),
        ("diffs", 0.51, 2, [0.8333333 / 2, -0.4 / 2]),
        ("diffs", 0.49, 2, [0.5 / 2, -0.6 / 2]),
        ("drawdown_lower", 0.51, None, [0, 0]),
        ("drawdown_lower", 0.49, 2, [0, 0]),
        ("drawdown_upper", 0.25, None, [0, 0.8]),
        ("drawdown_upper", 0.49, 2, [0, 0.5 / 2]),
        ("across", 0.51, None, [0.1, -0.5]),
        ("across", 0.49, 2, [0.05, -0.25]),
    ],
)
def test_cvar_metrics(metric, alpha, baseline, expected):
    if metric == "diffs":
        result = rel.short_term_risk(CVAR, alpha, baseline)
    elif metric == "drawdown_lower":
        result = rel.long_term_risk(CVAR, alpha, baseline, tail="lower")
    elif metric == "drawdown_upper":
        result = rel.long_term_risk(CVAR, alpha, baseline, tail="upper")
    else:
        result = rel.risk_across_runs(CVAR, alpha, baseline=baseline)
    np.testing.assert_allclose(result, expected, rtol=1e-6)


@pytest.mark.parametrize(
    "curves, eval_points, window, baseline, expected",
    [
        ([np.array([[101, 201, 301, 401], [1, 2, 3, 4]])], [101, 401], 1, None, [[1, 4]]),
        (
            [
                np.array([[1, 1001, 2001, 3001, 4001], [-1, -2, -3, -4, -5]]),
                np.array([[1, 1001, 2001, 3001], [1, 3, 2, 1.2]]),
            ],
            [1001, 2001],
            1001,
            None,
            [[-1.5, -2.5], [2, 2.5]],
        ),
        (SHORT_AND_LONG, None, None, None, [[4.5], [7.6]]),
        (SHORT_AND_LONG, None, None, 0.8, [[4.5 / 0.8], [7.6 / 0.8]]),
        ([np.array([range(2), [7.5, 7.7]])], None, None, (0.8, 10.3), [[0.71578947368]]),
        ([np.array([range(3), [7.5, 7.7, 1.0]])], None, None, None, [[7.5]]),
    ],
)
def test_median_performance(curves, eval_points, window, baseline, expected):
    result = rel.median_performance(curves, window_size=window, eval_points=eval_points, baseline=baseline)
    np.testing.assert_allclose(result, expected)


ROLLOUTS = [np.array([range(5), [-1, 2, 5, 7, 3]]), np.array([range(5), [6, 5, 1, 34, 2]])]


def test_rollout_metrics_of_the_reference():
    np.testing.assert_array_equal(rel.dispersion_across_rollouts(ROLLOUTS, baseline="median_perf"), [3 / 3, 4 / 5])
    np.testing.assert_allclose(rel.risk_across_rollouts(ROLLOUTS, alpha=0.49, baseline=0.5), [0.5 / 0.5, 1.5 / 0.5])
    np.testing.assert_allclose(rel.risk_across_rollouts(ROLLOUTS, 0.49, 0.7, tail="upper"), [6 / 0.7, 20 / 0.7])

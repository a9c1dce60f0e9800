"""troupe_metrics' public API against the reference implementations' own results on one fixed dataset.

``data/reference/`` holds 3 tasks x 3 algorithms x 5 runs x 200 evaluations (``dataset.npz``), a
marl-eval JSON of the same runs, and what rl-reliability-metrics, rliable 1.2.0 and marl-eval
computed on them (``reference.json``; ``make_reference.py`` and README.md there say how).  Exact
results must agree to rounding; bootstrap and permutation results, whose random draws differ
from the reference's, to within their Monte-Carlo error.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from troupe_metrics import Curve, load_runs, ranking
from troupe_metrics import aggregates as agg
from troupe_metrics import marl_eval as me
from troupe_metrics import reliability as rel
from troupe_metrics.curve_ops import across_runs, curve_range

DATA = Path(__file__).parent / "data" / "reference"
EVAL_POINTS = [50_000 + 100_000 * k for k in range(20)]
W, W_TRIMMED = 100_000, 99_000

# the reference classes and constructor arguments make_reference.py used, by the name it stored them under
ONLINE = {
    "IqrWithinRuns": (
        "IqrWithinRuns",
        {"window_size": W_TRIMMED, "eval_points": EVAL_POINTS, "baseline": "curve_range"},
    ),
    "MadWithinRuns": (
        "MadWithinRuns",
        {"window_size": W_TRIMMED, "eval_points": EVAL_POINTS, "baseline": "curve_range"},
    ),
    "StddevWithinRuns": (
        "StddevWithinRuns",
        {"window_size": W_TRIMMED, "eval_points": EVAL_POINTS, "baseline": "curve_range"},
    ),
    **{
        name: (name, {"eval_points": EVAL_POINTS, "window_size": W, "baseline": "curve_range"})
        for name in ("IqrAcrossRuns", "MadAcrossRuns", "StddevAcrossRuns", "LowerCVaROnAcross", "UpperCVaROnAcross")
    },
    **{
        name: (name, {"baseline": "curve_range"})
        for name in (
            "LowerCVaROnDiffs",
            "UpperCVaROnDiffs",
            "LowerCVaROnDrawdown",
            "UpperCVaROnDrawdown",
            "LowerCVaROnRaw",
            "UpperCVaROnRaw",
        )
    },
    "MedianPerfDuringTraining": ("MedianPerfDuringTraining", {"window_size": W, "eval_points": EVAL_POINTS}),
    "MaxDrawdown": ("MaxDrawdown", {}),
    "MaxDrawdown(baseline=-1, mean_normalize)": ("MaxDrawdown", {"baseline": -1.0, "mean_normalize": True}),
    "HighFreqEnergyWithinRuns": ("HighFreqEnergyWithinRuns", {"thresh": 1e-5}),
}
OFFLINE = {
    "IqrAcrossRollouts": {"baseline": "median_perf"},
    "MadAcrossRollouts": {"baseline": "median_perf"},
    "StddevAcrossRollouts": {"baseline": "median_perf"},
    "LowerCVaRAcrossRollouts": {"alpha": 0.1},
    "UpperCVaRAcrossRollouts": {"alpha": 0.1},
    "MedianPerfAcrossRollouts": {"baseline": (0.1, 1.1)},
}


@cache
def reference() -> dict:
    return json.loads((DATA / "reference.json").read_text())


@cache
def dataset() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with np.load(DATA / "dataset.npz") as data:
        return data["steps"], data["values"], data["rollouts"]


def curves(a: int, t: int) -> list[Curve]:
    steps, values, _ = dataset()
    return [Curve(steps, v) for v in values[a, t]]


def cells():
    ref = reference()
    for a, algo in enumerate(ref["algorithms"]):
        for t, task in enumerate(ref["tasks"]):
            yield a, t, f"{algo}/{task}"


# ------------------------------------------------------------------ metrics
@pytest.mark.parametrize("stored", sorted(ONLINE))
def test_online_metrics_equal_the_reference(stored):
    name, params = ONLINE[stored]
    metric = rel.reference_metric(name, **params)
    for a, t, key in cells():
        np.testing.assert_allclose(metric(curves(a, t)), reference()["online"][stored][key], rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("name", sorted(OFFLINE))
def test_rollout_metrics_equal_the_reference(name):
    _, _, rollouts = dataset()
    metric = rel.reference_metric(name, **OFFLINE[name])
    for a, t, key in cells():
        np.testing.assert_allclose(metric(list(rollouts[a, t])), reference()["offline"][name][key], rtol=1e-12)


def test_every_reference_metric_is_checked():
    assert {name for name, _ in ONLINE.values()} | set(OFFLINE) == set(rel.REFERENCE)


# ---------------------------------------------------- rankings and their tests
def _collapsed(name: str) -> dict[str, dict[str, np.ndarray]]:
    """Our values of the reference metric, collapsed over one timeframe (the median over the eval points)."""
    metric = rel.reference_metric(name, **ONLINE[name][1])
    per_point = "P" in rel.REFERENCE[name].dims
    ref = reference()
    out: dict[str, dict[str, np.ndarray]] = {}
    for a, t, _ in cells():
        value = metric(curves(a, t))
        value = ranking.collapse(value, EVAL_POINTS) if per_point else value
        out.setdefault(ref["algorithms"][a], {})[ref["tasks"][t]] = np.atleast_1d(value)
    return out


@pytest.mark.parametrize("name, bigger", [("IqrAcrossRuns", False), ("LowerCVaROnDiffs", True)])
def test_mean_ranks_equal_the_reference(name, bigger):
    expected = reference()["ranking"][name]
    values = _collapsed(name)
    for algo, per_task in values.items():
        ours = np.concatenate([per_task[t] for t in reference()["tasks"]])
        np.testing.assert_allclose(ours, np.ravel(expected["collapsed"][algo]), rtol=1e-12)
    assert ranking.mean_ranks(values, bigger) == pytest.approx(expected["mean_ranks"], rel=1e-12)
    assert ranking.normalised_mean_ranks(values, bigger) == pytest.approx(expected["normalised_mean_ranks"], rel=1e-12)


def _iqr_across_recompute(a1: int, a2: int):
    """``recompute`` for IqrAcrossRuns on the reference's parameters: the metric on each split of the pooled runs."""
    tasks = reference()["tasks"]
    pooled = {task: curves(a1, t) + curves(a2, t) for t, task in enumerate(tasks)}
    at_points = {task: across_runs(c, EVAL_POINTS, W, None) for task, c in pooled.items()}  # runs x points
    ranges = {task: np.array([curve_range(c) for c in runs]) for task, runs in pooled.items()}

    def metric(task: str, idx: np.ndarray) -> np.ndarray:
        values = at_points[task][idx]  # splits x runs x points
        q75, q25 = np.percentile(values, [75, 25], axis=1)
        per_point = (q75 - q25) / np.median(ranges[task][idx], axis=1)[:, None]
        return np.median(per_point, axis=1)  # collapsed over the one timeframe

    def recompute(task: str, first: np.ndarray, second: np.ndarray):
        return metric(task, first), metric(task, second)

    return recompute


def test_the_recompute_callback_is_the_metric():
    values = _collapsed("IqrAcrossRuns")
    recompute = _iqr_across_recompute(0, 1)
    first, second = recompute("task0", np.array([[0, 1, 2, 3, 4]]), np.array([[5, 6, 7, 8, 9]]))
    np.testing.assert_allclose([first[0], second[0]], [values["alpha"]["task0"][0], values["beta"]["task0"][0]])


def test_across_run_permutation_p_values_are_the_references():
    """Regression: the runs were split by the number of metric values (1 per task), which gave p = 0."""
    values = _collapsed("IqrAcrossRuns")
    expected = reference()["ranking"]["IqrAcrossRuns"]["p_values"]
    algos, tasks = reference()["algorithms"], reference()["tasks"]
    for pair, p_reference in expected.items():
        first, second = pair.split(",")
        seen: list[tuple[int, int]] = []
        inner = _iqr_across_recompute(algos.index(first), algos.index(second))

        def recompute(task, a, b, inner=inner, seen=seen):
            seen.append((a.shape[1], b.shape[1]))
            return inner(task, a, b)

        test = ranking.permutation_test(
            values, first, second, False, 4000, seed=1, recompute=recompute, n_runs=dict.fromkeys(tasks, (5, 5))
        )
        assert set(seen) == {(5, 5)}  # every split is of the runs, 5 and 5
        # the reference drew 1000 permutations: its p has a standard error of up to 0.016, ours 0.008
        assert test.p_value == pytest.approx(p_reference, abs=0.06), pair


def test_per_run_permutation_p_values_are_the_references():
    values = _collapsed("LowerCVaROnDiffs")
    for pair, p_reference in reference()["ranking"]["LowerCVaROnDiffs"]["p_values"].items():
        first, second = pair.split(",")
        test = ranking.permutation_test(values, first, second, True, 4000, seed=1)
        assert test.p_value == pytest.approx(p_reference, abs=0.06), pair


def test_per_run_bootstrap_intervals_of_the_mean_rank_are_the_references():
    values = _collapsed("LowerCVaROnDiffs")
    expected = reference()["ranking"]["LowerCVaROnDiffs"]["bootstrap_intervals"]
    for algo, (lo, hi) in expected.items():
        ours = ranking.bootstrap_mean_rank(values, algo, True, 4000, seed=1)
        np.testing.assert_allclose(ours, [lo, hi], atol=0.35)  # mean ranks of 15 values move in steps of 1/15


def test_correction_thresholds_are_the_references():
    expected = reference()["ranking"]["thresholds"]
    m = 3  # 3 algorithms, 3 pairs
    np.testing.assert_allclose(ranking.correction_thresholds(m, 0.05), expected["benjamini-yekutieli"], rtol=1e-15)
    np.testing.assert_allclose(ranking.correction_thresholds(m, 0.05, "bonferroni"), [expected["bonferroni"]] * 3)


# ----------------------------------------------------------------- rliable
def scores() -> dict[str, np.ndarray]:
    return {a: np.asarray(s) for a, s in reference()["rliable"]["scores"].items()}


def test_aggregate_point_estimates_equal_rliable():
    for name, per_algo in reference()["rliable"]["points"].items():
        for algo, expected in per_algo.items():
            assert agg.AGGREGATES[name](scores()[algo]) == pytest.approx(expected, rel=1e-12), (name, algo)


def test_probability_of_improvement_and_profiles_equal_rliable():
    ref = reference()["rliable"]
    s = scores()
    for pair, expected in ref["probability_of_improvement"].items():
        x, y = pair.split(",")
        assert agg.probability_of_improvement(s[x], s[y]) == pytest.approx(expected, rel=1e-12)
    for algo, expected in ref["performance_profiles"].items():
        np.testing.assert_allclose(agg.performance_profile(s[algo], ref["taus"]), expected, rtol=1e-12)


def test_sample_efficiency_iqm_equals_rliable():
    _, values, _ = dataset()
    ref = reference()["rliable"]
    lo, hi = values.min(axis=(0, 2, 3), keepdims=True), values.max(axis=(0, 2, 3), keepdims=True)
    normed = (values - lo) / (hi - lo)
    for a, algo in enumerate(reference()["algorithms"]):
        per_frame = np.transpose(normed[a][..., ref["frames"]], (1, 0, 2))  # runs x tasks x frames
        ours = [agg.aggregate_iqm(per_frame[..., f]) for f in range(len(ref["frames"]))]
        np.testing.assert_allclose(ours, ref["sample_efficiency_iqm"][algo], rtol=1e-12)


INTERVALS = [
    ("median", "percentile", False),
    ("iqm", "percentile", False),
    ("median", "basic", False),
    ("iqm", "bc", False),
    ("iqm", "bca", False),
    ("median", "percentile", True),
    ("iqm", "percentile", True),
]


@pytest.mark.parametrize("name, method, task_bootstrap", INTERVALS)
def test_interval_estimates_are_rliables(name, method, task_bootstrap):
    """Bounds within Monte-Carlo error of rliable's (50 000 resamples); ours use 10 000.

    Regression (task_bootstrap=True): a task drawn twice got the same run resample twice.
    """
    key = f"{name}/{method}" + ("/task_bootstrap" if task_bootstrap else "")
    expected = reference()["rliable"]["intervals"][key]
    _, ours = agg.interval_estimates(
        scores(), agg.AGGREGATES[name], reps=10_000, seed=3, task_bootstrap=task_bootstrap, method=method
    )
    for algo, bounds in expected.items():
        np.testing.assert_allclose(ours[algo][:, 0], bounds, atol=0.012, err_msg=f"{key} {algo}")


# ----------------------------------------------------------------- marl-eval
def test_marl_eval_normalisation_and_matrices_equal_marl_evals():
    runs = load_runs(DATA / "marl_eval.json")
    expected = reference()["marl_eval"]
    absolute, per_step = me.score_matrices(runs)
    for algo in reference()["algorithms"]:
        np.testing.assert_allclose(absolute[algo], expected["absolute"][algo], rtol=1e-12)
        np.testing.assert_allclose(per_step[algo], expected["per_step"][algo], rtol=1e-12)


def test_marl_eval_per_step_aggregation():
    runs = load_runs(DATA / "marl_eval.json")
    for task, per_algo in reference()["marl_eval"]["aggregated_per_task"].items():
        ours = me.per_step_aggregate(runs, task)
        for algo, expected in per_algo.items():
            _, mean, ci = ours[algo]
            np.testing.assert_allclose(mean, expected["mean"], rtol=1e-12)
            # marl-eval divides by sqrt(10) whatever the number of runs; we by sqrt(5), the runs there are
            np.testing.assert_allclose(ci * np.sqrt(5) / np.sqrt(10), expected["ci"], rtol=1e-12)

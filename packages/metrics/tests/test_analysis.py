"""The paper's metrics, alignment, aggregates, rankings, tables and the command line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from troupe_metrics import Curve, EpisodeReturns, Run, RunSet, load_runs, ranking, tables
from troupe_metrics import aggregates as agg
from troupe_metrics.align import align
from troupe_metrics.cli import main
from troupe_metrics.paper import average_returns, max_returns, normalised_returns, win_rates

LOGS = Path(__file__).parent / "data" / "logs"


def run(algo, task, seed, values, steps=None, config=None, **extra):
    steps = np.arange(len(values)) * 10.0 if steps is None else steps
    return Run(algo, task, seed, {"return": Curve(steps, values)}, config=config or {"lr": 1}, **extra)


# -------------------------------------------------------------- alignment
def test_alignment_rule():
    a = Curve([0, 100, 200, 300], [0, 1, 2, 3])
    b = Curve([3, 104, 199], [10, 11, 12])
    grid, values = align([a, b])
    np.testing.assert_array_equal(grid, [1.5, 102.0, 199.5])  # median of the k-th steps, shortest run's length
    np.testing.assert_array_equal(values, [[0, 1, 2], [10, 11, 12]])
    grid, values = align([a, b], grid=np.array([0.0, 300.0]), tolerance=10)
    np.testing.assert_array_equal(values, [[0, 3], [10, np.nan]])  # b has no step within 10 of 300


# ----------------------------------------------------------- paper metrics
def test_max_returns_picks_the_best_config_and_step():
    runs = RunSet(
        [
            run("iql", "t", 0, [0, 4, 2], config={"lr": 1}),
            run("iql", "t", 1, [0, 2, 4], config={"lr": 1}),  # config lr=1: mean [0, 3, 3]
            run("iql", "t", 0, [0, 1, 5], config={"lr": 2}),
            run("iql", "t", 1, [0, 1, 4], config={"lr": 2}),  # config lr=2: mean [0, 1, 4.5] -> best at step 20
        ]
    )
    [(key, est)] = max_returns(runs).items()
    assert key == ("t", "iql")
    assert est.step == 20 and est.values == (5.0, 4.0)
    assert est.mean == 4.5 and est.std == pytest.approx(0.5)  # population std over seeds
    assert est.config_id == runs[2].config_id
    avg = average_returns(runs)[("t", "iql")]
    assert avg.config_id == est.config_id and avg.values == pytest.approx((2.0, 5.0 / 3))


def test_max_returns_use_per_episode_returns_when_present():
    episodes = EpisodeReturns([0, 10], [np.array([0.0, 0.0]), np.array([1.0, 2.0, 6.0])])
    r = run("a", "t", 0, [0.0, 2.5], episodes={"return": episodes})
    assert max_returns(RunSet([r]))[("t", "a")].values == (3.0,)


def test_normalised_returns_per_task_then_per_env():
    runs = RunSet(
        [
            run("a", "lbf/x-v0", 0, [0.0, 2.0]),  # average 1
            run("b", "lbf/x-v0", 0, [0.0, 6.0]),  # average 3
            run("a", "lbf/y-v0", 0, [10.0, 10.0]),  # 10
            run("b", "lbf/y-v0", 0, [20.0, 20.0]),  # 20
        ]
    )
    norm = normalised_returns(runs)
    assert norm[("lbf", "a")].values == (0.0, 0.0) and norm[("lbf", "b")].values == (1.0, 1.0)


def test_win_rates_ignore_runs_without_them():
    r = run("qmix", "3m", 0, [0.0, 1.0])
    r.curves["win_rate"] = Curve([0, 10], [0.2, 0.9])
    assert win_rates(RunSet([r, run("iql", "3m", 0, [1, 2])]))[("3m", "qmix")].mean == pytest.approx(0.9)


def test_fixture_tables_match_a_hand_computation():
    runs = load_runs(LOGS / "epymarl")
    est = max_returns(runs)[("lbforaging:Foraging-8x8-2p-3f-v3", "ia2c")]
    _, values = align([r.curve("return") for r in runs.filter(algorithm="ia2c")])
    k = int(np.nanargmax(np.nanmean(values, axis=0)))
    assert est.mean == pytest.approx(np.nanmean(values[:, k]))
    md = tables.to_markdown(max_returns(runs))
    assert "**0.38 ± 0.13**" in md and "| 0.05 ± 0.05 |" in md


# ------------------------------------------------------------------ tables
def test_tables_bold_every_best_and_escape_latex():
    from troupe_metrics.paper import Estimate

    est = {
        ("8x8_coop", "A"): Estimate(1.0, 0.1, (0.9, 1.1)),
        ("8x8_coop", "B"): Estimate(1.0, 0.2, (0.8, 1.2)),
        ("8x8_coop", "C"): Estimate(0.5, 0.0, (0.5, 0.5)),
    }
    md = tables.to_markdown(est)
    assert md.splitlines()[2] == "| 8x8_coop | **1.00 ± 0.10** | **1.00 ± 0.20** | 0.50 ± 0.00 |"
    tex = tables.to_latex(est, caption="max returns")
    assert r"8x8\_coop & \textbf{1.00 $\pm$ 0.10}" in tex and r"\caption{max returns}" in tex
    csv_text = tables.to_csv(est)
    assert csv_text.splitlines()[0] == "task,algorithm,mean,std,n,config_id,step"
    assert tables.to_markdown(est, bigger_is_better=False).count("**") == 2
    page = tables.to_html(est)
    assert "<td><strong>1.00 ± 0.10</strong></td>" in page and "<td>0.50 ± 0.00</td>" in page


def test_tables_show_n_where_the_spread_is_unknown_or_the_seeds_differ():
    from troupe_metrics.paper import Estimate

    single = {("t", "A"): Estimate(0.93, 0.0, (0.93,)), ("t", "B"): Estimate(0.5, 0.0, (0.5,))}
    assert tables.to_markdown(single).splitlines()[2] == "| t | **0.93 (n = 1)** | 0.50 (n = 1) |"
    assert "0.93 (n = 1)" in tables.to_latex(single) and "$\\pm$" not in tables.to_latex(single)
    mixed = {("t", "A"): Estimate(0.9, 0.1, (0.8, 1.0)), ("t", "B"): Estimate(0.5, 0.1, (0.4, 0.5, 0.6))}
    assert tables.to_markdown(mixed).splitlines()[2] == "| t | **0.90 ± 0.10 (n = 2)** | 0.50 ± 0.10 (n = 3) |"


# -------------------------------------------------------------- aggregates
SCORES = np.array([[0.1, 0.9, 0.5], [0.2, 0.8, 0.4], [0.3, 1.2, 0.6], [0.4, 0.7, 0.3]])


def test_aggregates_follow_rliable():
    assert agg.aggregate_mean(SCORES) == pytest.approx(SCORES.mean(axis=0).mean())
    assert agg.aggregate_median(SCORES) == pytest.approx(np.median(SCORES.mean(axis=0)))
    # IQM of 12 scores: trim int(0.25 * 12) = 3 from each end, mean of the middle 6
    middle = np.sort(SCORES.ravel())[3:9]
    assert (
        agg.aggregate_iqm(SCORES) == pytest.approx(middle.mean()) == pytest.approx(stats.trim_mean(SCORES, 0.25, None))
    )
    assert agg.aggregate_optimality_gap(SCORES) == pytest.approx(1 - np.minimum(SCORES, 1).mean())


def test_probability_of_improvement_counts_ties_half():
    x = np.array([[1.0], [2.0]])
    y = np.array([[1.0], [0.0]])
    # pairs: (1,1) tie, (1,0) win, (2,1) win, (2,0) win -> 3.5 / 4
    assert agg.probability_of_improvement(x, y) == pytest.approx(0.875)
    assert agg.probability_of_improvement(x, x) == pytest.approx(0.5)


def test_intervals_are_seeded_and_contain_the_point():
    scores = {"a": SCORES, "b": SCORES * 0.5}
    p1, ci1 = agg.interval_estimates(scores, agg.aggregate_iqm, reps=300, seed=7)
    _, ci2 = agg.interval_estimates(scores, agg.aggregate_iqm, reps=300, seed=7)
    _, ci3 = agg.interval_estimates(scores, agg.aggregate_iqm, reps=300, seed=8)
    np.testing.assert_array_equal(ci1["a"], ci2["a"])
    assert not np.array_equal(ci1["a"], ci3["a"])
    for k in scores:
        assert ci1[k][0, 0] <= p1[k][0] <= ci1[k][1, 0]
    probs, pci = agg.probability_of_improvement_intervals({"a,b": (SCORES, SCORES * 0.5)}, reps=200, seed=0)
    assert probs["a,b"] > 0.5 and pci["a,b"][0] <= probs["a,b"] <= pci["a,b"][1]


def test_performance_profile_is_strictly_above():
    profile = agg.performance_profile(np.array([[0.0, 0.5], [1.0, 0.5]]), [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(profile, [0.75, 0.25, 0.0])
    avg = agg.performance_profile(np.array([[0.0, 0.5], [1.0, 0.5]]), [0.4], use_score_distribution=False)
    np.testing.assert_array_equal(avg, [1.0])


def test_aggregates_reject_bad_scores():
    with pytest.raises(ValueError, match=r"\(runs, tasks\)"):
        agg.aggregate_iqm(np.zeros(3))
    with pytest.raises(ValueError, match="NaN"):
        agg.aggregate_mean(np.array([[np.nan]]))


# ----------------------------------------------------------------- ranking
def test_ranks_per_task_with_ties_and_direction():
    values = {"a": {"t": np.array([1.0, 2.0])}, "b": {"t": np.array([2.0, 5.0])}}
    r = ranking.ranks(values, bigger_is_better=False)
    np.testing.assert_array_equal(r["a"]["t"], [1.0, 2.5])  # the two 2.0 share rank 2.5
    np.testing.assert_array_equal(r["b"]["t"], [2.5, 4.0])
    up = ranking.ranks(values, bigger_is_better=True)
    np.testing.assert_array_equal(up["b"]["t"], [2.5, 1.0])  # flipped: 1 = best
    assert ranking.mean_ranks(values, False) == {"a": 1.75, "b": 3.25}


def test_collapse_timeframes():
    points = [0, 10, 20, 30, 40, 50, 60]
    values = np.array([[1, 2, 3, 4, 5, 6, 7]])
    np.testing.assert_array_equal(ranking.collapse(values, points), [4.0])
    # three timeframes of length 20: [0, 20), [20, 40), [40, ...]
    np.testing.assert_array_equal(ranking.collapse(values, points, 3, 0), [1.5])
    np.testing.assert_array_equal(ranking.collapse(values, points, 3, 2), [6.0])


def test_bootstrap_and_permutation_are_seeded_and_sensible():
    rng = np.random.default_rng(0)
    values = {
        "good": {t: rng.normal(0.0, 1.0, 10) for t in "xyz"},
        "bad": {t: rng.normal(5.0, 1.0, 10) for t in "xyz"},
        "twin": {t: rng.normal(0.0, 1.0, 10) for t in "xyz"},
    }
    ci1 = ranking.bootstrap_mean_rank(values, "good", False, 200, seed=1)
    ci2 = ranking.bootstrap_mean_rank(values, "good", False, 200, seed=1)
    np.testing.assert_array_equal(ci1, ci2)
    assert ci1[0] <= ranking.mean_ranks(values, False)["good"] <= ci1[1]
    far = ranking.permutation_test(values, "good", "bad", False, 300, seed=0)
    near = ranking.permutation_test(values, "good", "twin", False, 300, seed=0)
    assert far.statistic > 0 and far.p_value < 0.01
    assert near.p_value > 0.05


def test_across_run_permutation_splits_the_runs_not_the_values():
    """Regression: with one value per task the callback got 1 + 1 index sets instead of the runs."""
    rng = np.random.default_rng(0)
    runs = {"a": rng.normal(0, 1, 3), "b": rng.normal(0, 3, 4)}  # 3 and 4 runs, one value per task: their std
    values = {name: {"t": np.array([r.std(ddof=1)])} for name, r in runs.items()}
    pooled = np.concatenate([runs["a"], runs["b"]])
    shapes = []

    def recompute(task, first, second):
        shapes.append((first.shape, second.shape))
        return pooled[first].std(axis=1, ddof=1), pooled[second].std(axis=1, ddof=1)

    test = ranking.permutation_test(values, "a", "b", False, 200, seed=0, recompute=recompute, n_runs={"t": (3, 4)})
    assert shapes == [((200, 3), (200, 4))]
    # one task, one value each: every split's statistic is +-1, so no split is less extreme than the data
    assert test.statistic == 1.0 and test.p_value == 1.0
    with pytest.raises(ValueError, match="needs both recompute and n_runs"):
        ranking.permutation_test(values, "a", "b", False, 10, recompute=recompute)


def test_across_run_bootstrap_takes_recomputed_samples():
    values = {"a": {"t": np.array([1.0])}, "b": {"t": np.array([2.0])}}
    always_best = {"t": np.zeros((50, 1))}
    np.testing.assert_array_equal(ranking.bootstrap_mean_rank(values, "b", False, 50, resampled=always_best), [1, 1])


def test_vectorised_across_run_bootstrap_equals_the_metric():
    from troupe_metrics.analysis import _across_run_samples, metric_value

    rng = np.random.default_rng(3)
    for n_points in (8, 15):  # all eval points, then every second one
        grid = np.arange(n_points) * 10.0
        curves = [Curve(grid, np.cumsum(rng.normal(1, 1, grid.size))) for _ in range(6)]
        idx = rng.integers(0, 6, size=(5, 6))
        for name in ("DR", "RR"):
            fast = _across_run_samples(name, curves, idx)
            slow = [metric_value(name, [curves[i] for i in row], grid)[0] for row in idx]
            np.testing.assert_allclose(fast, slow)


def test_pairwise_comparisons_find_the_clear_difference():
    from troupe_metrics.analysis import pairwise_comparisons, reliability_analysis

    rng = np.random.default_rng(0)
    steps = np.arange(12) * 10.0
    runs = RunSet(
        [
            Run(a, t, s, {"return": Curve(steps, np.cumsum(rng.normal(1, noise, 12)))}, config={"a": a})
            for a, noise in (("calm", 0.05), ("wild", 2.0))
            for t in ("x", "y", "z")
            for s in range(6)
        ]
    )
    result = reliability_analysis(runs, n_bootstrap=100, seed=0)
    assert result.mean_ranks["DT"]["calm"] < result.mean_ranks["DT"]["wild"]
    tests = pairwise_comparisons(result, n_permutations=200, seed=0)
    ((dt, significant, _),) = tests["DT"]
    assert dt.p_value < 0.01 and significant
    assert set(tests) == {"DT", "SRT", "LRT", "DR", "RR"}


def test_multiple_comparison_thresholds_are_the_references():
    # m = 3: Benjamini-Yekutieli thresholds alpha * i / (3 * c(i)) = 0.05 * [1/3, 2/4.5, 3/5.5]
    by = ranking.correction_thresholds(3, 0.05)
    np.testing.assert_allclose(by, 0.05 * np.array([1 / 3, 2 / 4.5, 3 / 5.5]))
    np.testing.assert_allclose(ranking.correction_thresholds(3, 0.05, "bonferroni"), [0.05 / 3] * 3)
    reject, thresholds = ranking.significant([0.01, 0.5, 0.02], alpha=0.05)
    np.testing.assert_array_equal(reject, [True, False, True])
    np.testing.assert_allclose(thresholds, by[[0, 2, 1]])  # each p-value gets the threshold of its rank
    # the reference rejects at p < t, so a p-value equal to its threshold is not significant
    reject, _ = ranking.significant([0.05 / 3, 0.5, 0.9], alpha=0.05, method="bonferroni")
    np.testing.assert_array_equal(reject, [False, False, False])
    reject, _ = ranking.significant([np.nextafter(0.05 / 3, 0), 0.5, 0.9], alpha=0.05, method="bonferroni")
    np.testing.assert_array_equal(reject, [True, False, False])
    with pytest.raises(ValueError, match="method must be one of"):
        ranking.significant([0.1], method="holm")


# -------------------------------------------------------------------- CLI
def test_cli_report_writes_tables_and_figures(tmp_path, capsys):
    assert main(["report", str(LOGS / "epymarl"), "--out", str(tmp_path), "--bootstrap", "50"]) == 0
    printed = capsys.readouterr().out
    assert "Maximum returns (Table 3)" in printed and "| ia2c |" in printed
    for name in (
        "max_returns.md",
        "max_returns.tex",
        "max_returns.csv",
        "average_returns.csv",
        "reliability.md",
        "normalised_returns.csv",
        "runs.csv",
        "normalised_returns.png",
        "reliability_ranks.pdf",
        "aggregates.png",
        "performance_profiles.pdf",
        "aggregates.csv",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    assert any(p.name.startswith("curves_") and p.suffix == ".png" for p in tmp_path.iterdir())


def test_cli_errors_name_the_file(tmp_path, capsys):
    broken = tmp_path / "results.json"
    broken.write_text('{"lbf": {"task": ')
    assert main(["report", str(broken)]) == 2
    assert "results.json: is not valid JSON" in capsys.readouterr().err
    assert main(["report", str(LOGS / "epymarl"), "--metric", "nope"]) == 2


def test_cli_help_explains_every_option():
    out = subprocess.run(
        [sys.executable, "-m", "troupe_metrics.cli", "report", "--help"], capture_output=True, text=True, check=True
    ).stdout
    for option in (
        "--format",
        "--out",
        "--metric",
        "--algorithm",
        "--task",
        "--decimals",
        "--bootstrap",
        "--seed",
        "--no-figures",
    ):
        assert option in out


def test_marl_eval_round_trip_through_the_cli(tmp_path, capsys):
    data = {
        "mpe": {
            "spread": {
                algo: {
                    f"seed_{s}": {
                        f"step_{k}": {"step_count": 100 * k, "return": [float(k * (s + 1) * (1 + (algo == "b")))]}
                        for k in range(6)
                    }
                    for s in range(3)
                }
                for algo in ("a", "b")
            }
        }
    }
    path = tmp_path / "m.json"
    path.write_text(json.dumps(data))
    assert main(["report", str(path), "--no-figures", "--bootstrap", "20"]) == 0
    assert "**" in capsys.readouterr().out

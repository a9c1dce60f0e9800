"""Compute the reference values in this folder with the reference implementations themselves.

NOT part of troupe-metrics or its tests: run it in a separate virtual environment that holds the
reference packages (see README.md here), never in the project's:

    python make_reference.py OUT_FOLDER [WORK_FOLDER]   # writes dataset.npz, marl_eval.json, reference.json

It needs rl-reliability-metrics (google-research/rl-reliability-metrics @ 50da84ba) and
marl-eval (PyPI id-marl-eval 0.0.4) on PYTHONPATH, and rliable 1.2.0 installed.  The dataset is
3 tasks x 3 algorithms x 5 runs x 200 evaluations (every 10 000 steps up to 2M, the reference's
example config), plus 50 rollout returns per run and a marl-eval JSON of the same runs.
"""

from __future__ import annotations

import json
import multiprocessing
import sys
import types
from pathlib import Path

import numpy as np

# rl-reliability-metrics' data loader imports TensorFlow for event files; we only give it CSV files
for name in ("tensorflow", "tensorboard", "tensorboard.backend", "tensorboard.backend.event_processing"):
    sys.modules.setdefault(name, types.ModuleType(name))
accumulator = types.ModuleType("tensorboard.backend.event_processing.event_accumulator")
sys.modules["tensorboard.backend.event_processing.event_accumulator"] = accumulator
sys.modules["tensorboard.backend.event_processing"].event_accumulator = accumulator

from marl_eval.utils import data_processing_utils as mev  # noqa: E402
from rl_reliability_metrics.analysis import data_def, stats, stats_utils  # noqa: E402
from rl_reliability_metrics.evaluation import eval_metrics  # noqa: E402
from rl_reliability_metrics.metrics import metrics_offline as off  # noqa: E402
from rl_reliability_metrics.metrics import metrics_online as on  # noqa: E402
from rliable import library as rly  # noqa: E402
from rliable import metrics as rlm  # noqa: E402

ALGOS, TASKS, N_RUNS = ("alpha", "beta", "gamma"), ("task0", "task1", "task2"), 5
STEPS = 10_000.0 * np.arange(1, 201)
EVAL_POINTS = [50_000 + 100_000 * k for k in range(20)]  # example.gin
W, W_TRIMMED, LOWPASS = 100_000, 99_000, 0.01


def dataset(seed: int = 16):
    rng = np.random.default_rng(seed)
    values = np.empty((3, 3, N_RUNS, STEPS.size))
    rollouts = np.empty((3, 3, N_RUNS, 50))
    for a in range(3):
        for t in range(3):
            skill = rng.uniform(0.4, 1.0)
            for r in range(N_RUNS):
                tau = rng.uniform(2e5, 8e5)
                curve = skill * (1 - np.exp(-STEPS / tau)) + rng.normal(0, 0.03 + 0.03 * a, STEPS.size)
                for _ in range(a + 1):  # a few sudden drops, more for later algorithms
                    at = rng.integers(20, 190)
                    curve[at : at + rng.integers(2, 10)] -= rng.uniform(0.1, 0.4)
                values[a, t, r] = curve
                rollouts[a, t, r] = curve[-1] + rng.normal(0, 0.05 + 0.05 * a, 50)
    return values, rollouts


def curves_of(values, a, t):
    return [np.stack([STEPS, values[a, t, r]]) for r in range(N_RUNS)]


ONLINE = {
    "IqrWithinRuns": lambda: on.IqrWithinRuns(W_TRIMMED, EVAL_POINTS, "curve_range"),
    "MadWithinRuns": lambda: on.MadWithinRuns(W_TRIMMED, EVAL_POINTS, "curve_range"),
    "StddevWithinRuns": lambda: on.StddevWithinRuns(W_TRIMMED, EVAL_POINTS, "curve_range"),
    "IqrAcrossRuns": lambda: on.IqrAcrossRuns(None, EVAL_POINTS, W, "curve_range"),
    "MadAcrossRuns": lambda: on.MadAcrossRuns(None, EVAL_POINTS, W, "curve_range"),
    "StddevAcrossRuns": lambda: on.StddevAcrossRuns(None, EVAL_POINTS, W, "curve_range"),
    "LowerCVaROnDiffs": lambda: on.LowerCVaROnDiffs(baseline="curve_range"),
    "UpperCVaROnDiffs": lambda: on.UpperCVaROnDiffs(baseline="curve_range"),
    "LowerCVaROnDrawdown": lambda: on.LowerCVaROnDrawdown(baseline="curve_range"),
    "UpperCVaROnDrawdown": lambda: on.UpperCVaROnDrawdown(baseline="curve_range"),
    "LowerCVaROnRaw": lambda: on.LowerCVaROnRaw(baseline="curve_range"),
    "UpperCVaROnRaw": lambda: on.UpperCVaROnRaw(baseline="curve_range"),
    "LowerCVaROnAcross": lambda: on.LowerCVaROnAcross(0.05, "curve_range", None, EVAL_POINTS, W),
    "UpperCVaROnAcross": lambda: on.UpperCVaROnAcross(0.05, "curve_range", None, EVAL_POINTS, W),
    "MedianPerfDuringTraining": lambda: on.MedianPerfDuringTraining(W, EVAL_POINTS),
    "MaxDrawdown": lambda: on.MaxDrawdown(),
    "MaxDrawdown(baseline=-1, mean_normalize)": lambda: on.MaxDrawdown(baseline=-1.0, mean_normalize=True),
    "HighFreqEnergyWithinRuns": lambda: on.HighFreqEnergyWithinRuns(thresh=1e-5),
}
# the same with the example config's low-pass filter (transfer-function form: BLAS-dependent)
LOWPASSED = {
    "IqrAcrossRuns": lambda: on.IqrAcrossRuns(LOWPASS, EVAL_POINTS, W, "curve_range"),
    "LowerCVaROnAcross": lambda: on.LowerCVaROnAcross(0.05, "curve_range", LOWPASS, EVAL_POINTS, W),
}
OFFLINE = {
    "IqrAcrossRollouts": lambda: off.IqrAcrossRollouts("median_perf"),
    "MadAcrossRollouts": lambda: off.MadAcrossRollouts("median_perf"),
    "StddevAcrossRollouts": lambda: off.StddevAcrossRollouts("median_perf"),
    "LowerCVaRAcrossRollouts": lambda: off.LowerCVaRAcrossRollouts(alpha=0.1),
    "UpperCVaRAcrossRollouts": lambda: off.UpperCVaRAcrossRollouts(alpha=0.1),
    "MedianPerfAcrossRollouts": lambda: off.MedianPerfAcrossRollouts(baseline=(0.1, 1.1)),
}


def metric_values(values, rollouts):
    out = {"online": {}, "lowpass_transfer_function": {}, "offline": {}}
    for table, metrics, data in (
        ("online", ONLINE, "curves"),
        ("lowpass_transfer_function", LOWPASSED, "curves"),
        ("offline", OFFLINE, "rollouts"),
    ):
        for name, make in metrics.items():
            out[table][name] = {}
            for a, algo in enumerate(ALGOS):
                for t, task in enumerate(TASKS):
                    if data == "curves":
                        inputs = curves_of(values, a, t)
                    else:
                        inputs = [np.stack([np.arange(50.0), rollouts[a, t, r]]) for r in range(N_RUNS)]
                    result = np.asarray(make()(inputs), dtype=np.float64)
                    out[table][name][f"{algo}/{task}"] = result.tolist()
    return out


def _resample(job) -> None:
    """One of the reference's resampling runs (bootstraps of one cell, or permutations of one pair)."""
    kind, prefix, paths_1, paths_2, seed = job
    evaluator = eval_metrics.Evaluator([ONLINE["IqrAcrossRuns"]()], timepoint_variable="Metrics/EnvironmentSteps")
    if kind == "bootstrap":
        evaluator.evaluate_with_bootstraps(paths_1, prefix, n_bootstraps=N_RANDOM, random_seed=seed)
    else:
        evaluator.evaluate_with_permutations(paths_1, paths_2, prefix, n_permutations=N_RANDOM, random_seed=seed)


N_RANDOM = 1000


def ranking_statistics(values, folder: Path, n_random: int = N_RANDOM):
    """Mean ranks, permutation p-values and bootstrap intervals with the reference's StatsRunner.

    The resampled metric values (the slow part) are kept in ``folder`` and reused when present.
    """
    runs_dir, results_dir, resampled_dir = folder / "runs", folder / "results", folder / "resampled"
    paths = {}
    for a, algo in enumerate(ALGOS):
        for t, task in enumerate(TASKS):
            for r in range(N_RUNS):
                path = runs_dir / algo / task / f"run{r}.csv"
                path.parent.mkdir(parents=True, exist_ok=True)
                rows = "\n".join(f"{s:.1f},{v!r}" for s, v in zip(STEPS, values[a, t, r]))
                path.write_text("Metrics/EnvironmentSteps,Metrics/AverageReturn\n" + rows + "\n")
                paths.setdefault((algo, task), []).append(str(path))
    metrics = [ONLINE["IqrAcrossRuns"](), ONLINE["LowerCVaROnDiffs"]()]
    evaluator = eval_metrics.Evaluator(metrics, timepoint_variable="Metrics/EnvironmentSteps")
    jobs = []
    for (algo, task), run_paths in paths.items():
        prefix = f"{results_dir}/{algo}/{task}/"
        evaluator.write_metric_params(prefix)
        evaluator.write_metric_params(f"{resampled_dir}/{algo}/{task}/")
        evaluator.write_results(evaluator.compute_metrics(evaluator.data_loader.load_input_data(run_paths)), prefix)
        jobs.append(("bootstrap", f"{resampled_dir}/{algo}/{task}/", run_paths, None, 0))
    for i, a1 in enumerate(ALGOS):
        for a2 in ALGOS[i + 1 :]:
            for t, task in enumerate(TASKS):
                evaluator.write_metric_params(f"{resampled_dir}/{a1}_{a1}/{task}/")  # the reference's quirk
                # each task its own seed: with one seed, every task gets the same splits, which correlates
                # the tasks' null distributions (the reference leaves the seed to the caller)
                prefix = f"{resampled_dir}/{a1}_{a2}/{task}/"
                jobs.append(("permutation", prefix, paths[(a1, task)], paths[(a2, task)], t))
    todo = [job for job in jobs if not list(Path(job[1]).glob("*_results.json"))]
    with multiprocessing.Pool(2) as pool:
        pool.map(_resample, todo)
    data = data_def.DataDef(str(results_dir), list(ALGOS), list(TASKS), N_RUNS)
    out = {}
    for metric in ("IqrAcrossRuns", "LowerCVaROnDiffs"):
        runner = stats.StatsRunner(data, metric, 1, n_random, None, str(resampled_dir))
        points = runner.get_timeframe_points(0)
        collapsed = runner.load_metric_results(list(ALGOS), points)
        ranks = runner.rank_per_task(collapsed)
        n_runs = N_RUNS if "R" in runner.result_dims else 1
        np.random.seed(0)
        out[metric] = {
            "collapsed": {a: collapsed[i].tolist() for i, a in enumerate(ALGOS)},
            "mean_ranks": {a: float(ranks[i].mean()) for i, a in enumerate(ALGOS)},
            "normalised_mean_ranks": {a: float(ranks[i].mean() / n_runs) for i, a in enumerate(ALGOS)},
            "p_values": {
                f"{a1},{a2}": float(runner.compare_algorithms(a1, a2, 0))
                for i, a1 in enumerate(ALGOS)
                for a2 in ALGOS[i + 1 :]
            },
            "bootstrap_intervals": {a: list(runner.bootstrap_confidence_interval(a, 0)) for a in ALGOS},
            "n_random_samples": n_random,
        }
    out["thresholds"] = {
        "benjamini-yekutieli": list(stats_utils.multiple_comparisons_correction(3, 0.05, "benjamini-yekutieli")),
        "bonferroni": stats_utils.multiple_comparisons_correction(3, 0.05, "bonferroni"),
        "n_algorithms": 3,
        "alpha": 0.05,
    }
    return out


def scores_of(values):
    """Per-run scores (runs x tasks): the mean of the last 20 evaluations, min-max normalised per task."""
    final = values[..., -20:].mean(axis=-1)  # algos x tasks x runs
    lo = final.min(axis=(0, 2), keepdims=True)
    hi = final.max(axis=(0, 2), keepdims=True)
    normed = (final - lo) / (hi - lo)
    return {algo: normed[a].T.copy() for a, algo in enumerate(ALGOS)}


def rliable_values(values, reps=50_000):
    scores = scores_of(values)
    out = {"scores": {a: s.tolist() for a, s in scores.items()}, "reps": reps}
    aggregates = {
        "mean": rlm.aggregate_mean,
        "median": rlm.aggregate_median,
        "iqm": rlm.aggregate_iqm,
        "optimality_gap": rlm.aggregate_optimality_gap,
    }
    out["points"] = {name: {a: float(f(s)) for a, s in scores.items()} for name, f in aggregates.items()}
    out["intervals"] = {}
    for name in ("median", "iqm"):
        for method in ("percentile", "basic", "bc", "bca"):
            for task_bootstrap in (False, True):
                if task_bootstrap and method != "percentile":
                    continue
                np.random.seed(0)
                _, ci = rly.get_interval_estimates(
                    scores, aggregates[name], method=method, task_bootstrap=task_bootstrap, reps=reps
                )
                key = f"{name}/{method}" + ("/task_bootstrap" if task_bootstrap else "")
                out["intervals"][key] = {a: np.ravel(v).tolist() for a, v in ci.items()}
    out["probability_of_improvement"] = {
        f"{x},{y}": float(rlm.probability_of_improvement(scores[x], scores[y])) for x in ALGOS for y in ALGOS if x != y
    }
    taus = np.linspace(0.0, 1.0, 11)
    np.random.seed(0)
    profiles, _ = rly.create_performance_profile(scores, taus, reps=10)
    out["taus"] = taus.tolist()
    out["performance_profiles"] = {a: np.ravel(p).tolist() for a, p in profiles.items()}
    # sample efficiency: IQM of the min-max normalised curves at every 20th evaluation
    frames = np.arange(9, 200, 20)
    lo, hi = values.min(axis=(0, 2, 3), keepdims=True), values.max(axis=(0, 2, 3), keepdims=True)
    normed = (values - lo) / (hi - lo)
    per_frame = {a: np.transpose(normed[i][..., frames], (1, 0, 2)) for i, a in enumerate(ALGOS)}  # runs x tasks x f
    out["frames"] = frames.tolist()
    out["sample_efficiency_iqm"] = {
        a: [float(rlm.aggregate_iqm(s[..., f])) for f in range(frames.size)] for a, s in per_frame.items()
    }
    return out


def marl_eval_data(values, seed: int = 7):
    """A marl-eval JSON of the runs: every 20th evaluation with 3 episode returns, and absolute metrics."""
    rng = np.random.default_rng(seed)
    data = {"lbf": {}}
    for t, task in enumerate(TASKS):
        for a, algo in enumerate(ALGOS):
            for r in range(N_RUNS):
                steps = {}
                for k, e in enumerate(range(9, 200, 20)):
                    episodes = values[a, t, r, e] + rng.normal(0, 0.02, 3)
                    steps[f"step_{k}"] = {"step_count": int(STEPS[e]), "return": [round(float(x), 6) for x in episodes]}
                best = values[a, t, r, 100:].max() + rng.normal(0, 0.02, 10)
                steps["absolute_metrics"] = {"return": [round(float(x), 6) for x in best]}
                data["lbf"].setdefault(task, {}).setdefault(algo, {})[f"seed_{r}"] = steps
    return data


def marl_eval_values(data):
    processed = mev.data_process_pipeline(json.loads(json.dumps(data)), ["return"])
    assert "extra" in processed, "marl-eval refused the data"
    per_task = {}
    for task in TASKS:
        agg = mev.get_and_aggregate_data_single_task(processed, "return", ["return"], task, "lbf")
        per_task[task] = {
            a: {"mean": list(map(float, agg[a]["mean"])), "ci": list(map(float, agg[a]["ci"]))} for a in ALGOS
        }
    processed = mev.data_process_pipeline(json.loads(json.dumps(data)), ["return"])
    absolute, per_step = mev.create_matrices_for_rliable(processed, "lbf", ["return"])
    # marl-eval's min/max update (if / elif) equals the true min/max on these data: checked here
    for task in TASKS:
        lists = [v["return"] for algo in data["lbf"][task].values() for run in algo.values() for v in run.values()]
        flat = np.concatenate(lists)
        lo = flat.min()
        norm = processed["lbf"][task][ALGOS[0]]["seed_0"]["absolute_metrics"]["mean_norm_return"]
        mean = np.mean(data["lbf"][task][ALGOS[0]]["seed_0"]["absolute_metrics"]["return"])
        assert abs(norm - (mean - lo) / (flat.max() - lo + 1e-6)) < 1e-12
    return {
        "absolute": {a: np.asarray(m).tolist() for a, m in absolute["mean_norm_return"].items()},
        "per_step": {a: np.asarray(m).tolist() for a, m in per_step["mean_norm_return"].items()},
        "aggregated_per_task": per_task,
    }


def main() -> None:
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    values, rollouts = dataset()
    np.savez_compressed(out / "dataset.npz", steps=STEPS, values=values, rollouts=rollouts)
    reference = {"algorithms": ALGOS, "tasks": TASKS, "eval_points": EVAL_POINTS, "numpy": np.__version__}
    reference.update(metric_values(values, rollouts))
    reference["rliable"] = rliable_values(values)
    marl = marl_eval_data(values)
    (out / "marl_eval.json").write_text(json.dumps(marl))
    reference["marl_eval"] = marl_eval_values(marl)
    (out / "reference.json").write_text(json.dumps(reference))  # all but the slow part, in case it fails
    reference["ranking"] = ranking_statistics(values, Path(sys.argv[2]) if len(sys.argv) > 2 else out / "work")
    (out / "reference.json").write_text(json.dumps(reference))


if __name__ == "__main__":
    main()

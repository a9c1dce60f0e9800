"""Time the full analysis of a paper-sized study with troupe-metrics.

7 algorithms x 17 tasks x 10 seeds, 41 evaluations each (the paper's protocol),
1000 bootstrap resamples: read the runs from CSV, compute maximum, average and
normalised returns, the reliability analysis (DT, SRT, LRT, DR, RR with mean
ranks and bootstrap intervals) and the aggregates (median, IQM, mean,
optimality gap with intervals, performance profiles).  Prints a table of
seconds per stage.  Target: under 10 s in total on the 2-core dev machine.

    python benchmarks/metrics.py [--bootstrap 1000]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from troupe_metrics import Curve, Run, RunSet, aggregates, load_runs
from troupe_metrics.analysis import pairwise_comparisons, reliability_analysis
from troupe_metrics.paper import average_returns, max_returns, normalised_returns
from troupe_metrics.writers import write_csv

ALGORITHMS = ("IQL", "IA2C", "MADDPG", "COMA", "Central-V", "VDN", "QMIX")
ENVS = {"mpe": 4, "smac": 5, "lbf": 5, "rware": 3}


def synthetic_study(seed: int = 0) -> RunSet:
    rng = np.random.default_rng(seed)
    steps = np.arange(41) * 50_000.0
    runs = []
    for env, n_tasks in ENVS.items():
        for t in range(n_tasks):
            task = f"{env}/task{t}-v0"
            for a, algo in enumerate(ALGORITHMS):
                skill = rng.uniform(0.2, 1.0)
                for s in range(10):
                    learning = skill * (1 - np.exp(-steps / rng.uniform(2e5, 1e6)))
                    values = learning + rng.normal(0, 0.05 + 0.02 * a, steps.size)
                    runs.append(Run(algo, task, s, {"return": Curve(steps, values)}, config={"algo": algo}))
    return RunSet(runs)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bootstrap", type=int, default=1000)
    args = parser.parse_args(argv)
    timings: list[tuple[str, float]] = []

    def timed(name, fn):
        t0 = time.perf_counter()
        result = fn()
        timings.append((name, time.perf_counter() - t0))
        return result

    study = synthetic_study()
    with tempfile.TemporaryDirectory() as tmp:
        path = write_csv(study, Path(tmp) / "study.csv")
        runs = timed("read CSV (1190 runs)", lambda: load_runs(path))
    maximum = timed("maximum returns", lambda: max_returns(runs))
    timed("average returns", lambda: average_returns(runs))
    timed("normalised returns", lambda: normalised_returns(runs))
    result = timed(
        f"reliability analysis ({args.bootstrap} bootstraps)",
        lambda: reliability_analysis(runs, n_bootstrap=args.bootstrap),
    )
    timed(
        f"pairwise permutation tests ({args.bootstrap} permutations)",
        lambda: pairwise_comparisons(result, n_permutations=args.bootstrap),
    )
    tasks = list(dict.fromkeys(t for t, _ in maximum))
    scores = {a: np.stack([maximum[(t, a)].values for t in tasks], axis=1) for a in ALGORITHMS}
    timed(
        f"aggregates with intervals ({args.bootstrap} reps)",
        lambda: aggregates.interval_estimates(
            scores, lambda s: [f(s) for f in aggregates.AGGREGATES.values()], reps=args.bootstrap, seed=0
        ),
    )
    timed(
        f"performance profiles ({args.bootstrap} reps)",
        lambda: aggregates.performance_profiles(scores, np.linspace(0, 1, 51), reps=args.bootstrap, seed=0),
    )
    total = sum(t for _, t in timings)
    print("| stage | seconds |\n|---|---|")
    for name, t in timings:
        print(f"| {name} | {t:.2f} |")
    print(f"| **total** | **{total:.2f}** |")


if __name__ == "__main__":
    main()

"""``troupe-metrics``: the paper's tables, reliability rankings and figures from logs.

troupe-metrics report results/sacred --out report/
troupe-metrics report runs.csv other_tool/ --metric win_rate --format auto
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from troupe_metrics import __version__, aggregates, tables
from troupe_metrics.analysis import METRICS, pairwise_comparisons, reliability_analysis
from troupe_metrics.paper import average_returns, max_returns, normalised_returns
from troupe_metrics.readers import FORMATS, LogFormatError, load_runs
from troupe_metrics.writers import _atomic_write, write_csv


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="troupe-metrics",
        description="Evaluation and reliability metrics of Papoudakis et al. "
        "on EPyMARL, SB3, TensorBoard, marl-eval or CSV logs.",
    )
    parser.add_argument("--version", action="version", version=f"troupe-metrics {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    report = sub.add_parser(
        "report",
        help="print the tables and write tables and figures",
        description="Read every run under PATH..., print the maximum and average returns tables (the paper's "
        "Tables 3 and 4) and the reliability mean ranks, and write tables (Markdown, LaTeX, CSV) and figures "
        "(PNG, PDF) to --out.",
    )
    report.add_argument("paths", nargs="+", metavar="PATH", help="log files or folders (searched recursively)")
    report.add_argument("--format", default="auto", choices=FORMATS, help="log format (default: detect per file)")
    report.add_argument("--out", type=Path, help="folder for the tables and figures (default: print only)")
    report.add_argument("--metric", default="return", help="curve to evaluate (default: return; e.g. win_rate)")
    report.add_argument("--algorithm", help="algorithm name for logs that do not record one (SB3, TensorBoard)")
    report.add_argument("--task", help="task name for logs that do not record one")
    report.add_argument("--decimals", type=int, default=2, help="decimals in the tables (default: 2)")
    report.add_argument("--bootstrap", type=int, default=1000, help="bootstrap resamples for intervals (default: 1000)")
    report.add_argument("--seed", type=int, default=0, help="seed of every random result (default: 0)")
    report.add_argument("--no-figures", action="store_true", help="skip the figures (no matplotlib needed)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _report(args)
    except (LogFormatError, ValueError, KeyError) as err:
        print(f"troupe-metrics: error: {err}", file=sys.stderr)
        return 2


def _report(args: argparse.Namespace) -> int:
    runs = load_runs(args.paths, args.format, algorithm=args.algorithm, task=args.task)
    runs = runs.filter(lambda r: args.metric in r.curves)
    if not runs:
        raise ValueError(f"no run has a {args.metric!r} curve; pick one with --metric")
    print(f"{len(runs)} runs: {len(runs.algorithms)} algorithms x {len(runs.tasks)} tasks ({args.metric})\n")
    maximum = max_returns(runs, args.metric)
    average = average_returns(runs, args.metric)
    normalised = normalised_returns(runs, args.metric)
    outputs = {
        "max_returns": maximum,
        "average_returns": average,
    }
    for name, estimates in outputs.items():
        title = "Maximum returns (Table 3)" if name == "max_returns" else "Average returns (Table 4)"
        print(f"## {title}\n")
        print(tables.to_markdown(estimates, decimals=args.decimals))
    reliability = None
    if len(runs.algorithms) >= 2:
        try:
            reliability = reliability_analysis(runs, args.metric, n_bootstrap=args.bootstrap, seed=args.seed)
        except ValueError as err:
            print(f"(no reliability ranking: {err})\n")
    comparisons = None
    if reliability is not None:
        print("## Reliability: mean rank per metric (1 = best), 95% bootstrap interval\n")
        print(_ranking_markdown(reliability))
        comparisons = pairwise_comparisons(reliability, n_permutations=args.bootstrap, seed=args.seed)
        print("## Pairwise permutation tests: p-values (* significant after Benjamini-Yekutieli, alpha 0.05)\n")
        print(_comparisons_markdown(comparisons))
    if args.out is None:
        return 0
    out = args.out
    for name, estimates in outputs.items():
        _atomic_write(out / f"{name}.md", tables.to_markdown(estimates, decimals=args.decimals))
        _atomic_write(
            out / f"{name}.tex", tables.to_latex(estimates, decimals=args.decimals, caption=name.replace("_", " "))
        )
        _atomic_write(out / f"{name}.csv", tables.to_csv(estimates))
    _atomic_write(out / "normalised_returns.csv", tables.to_csv(normalised))
    if reliability is not None:
        _atomic_write(
            out / "reliability.md", _ranking_markdown(reliability) + "\n" + _comparisons_markdown(comparisons)
        )
    write_csv(runs, out / "runs.csv", metrics=[args.metric])
    figures = not args.no_figures
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print('(figures skipped: matplotlib is missing; pip install "troupe-metrics[plot]")')
            figures = False
    if figures:
        _figures(runs, args, normalised, reliability, out)
    print(f"wrote tables{' and figures' if figures else ''} to {out}/")
    return 0


def _ranking_markdown(result) -> str:
    metrics = [m for m in METRICS if m in result.mean_ranks]
    algos = list(result.mean_ranks[metrics[0]])
    lines = ["| algorithm | " + " | ".join(metrics) + " |", "|---|" + "---|" * len(metrics)]
    for a in algos:
        cells = []
        for m in metrics:
            lo, hi = result.intervals[m][a]
            cells.append(f"{result.mean_ranks[m][a]:.2f} [{lo:.2f}, {hi:.2f}]")
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _comparisons_markdown(comparisons) -> str:
    metrics = [m for m in METRICS if m in comparisons]
    pairs = list(dict.fromkeys((c.first, c.second) for m in metrics for c, _ in comparisons[m]))
    lines = ["| pair | " + " | ".join(metrics) + " |", "|---|" + "---|" * len(metrics)]
    for pair in pairs:
        cells = []
        for m in metrics:
            hit = [(c, sig) for c, sig in comparisons[m] if (c.first, c.second) == pair]
            cells.append("n/a" if not hit else f"{hit[0][0].p_value:.3f}{'*' if hit[0][1] else ''}")
        lines.append(f"| {pair[0]} vs {pair[1]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _figures(runs, args, normalised, reliability, out: Path) -> None:
    from troupe_metrics import figures

    for task in runs.tasks:
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in task)
        for suffix in ("png", "pdf"):
            figures.training_curves(runs, task, args.metric, out / f"curves_{safe}.{suffix}")
    for suffix in ("png", "pdf"):
        figures.normalised_returns_bars(normalised, out / f"normalised_returns.{suffix}")
    if reliability is not None:
        for suffix in ("png", "pdf"):
            figures.ranking_bars(reliability.mean_ranks, reliability.intervals, out / f"reliability_ranks.{suffix}")
    scores = _normalised_scores(runs, args.metric)
    if scores:
        points, intervals = aggregates.interval_estimates(
            scores,
            lambda s: [f(s) for f in aggregates.AGGREGATES.values()],
            reps=args.bootstrap,
            seed=args.seed,
        )
        taus = np.linspace(0.0, 1.0, 51)
        profiles, bands = aggregates.performance_profiles(scores, taus, reps=args.bootstrap, seed=args.seed)
        for suffix in ("png", "pdf"):
            figures.interval_plot(points, intervals, list(aggregates.AGGREGATES), out / f"aggregates.{suffix}")
            figures.performance_profile_plot(taus, profiles, bands, out / f"performance_profiles.{suffix}")
        rows = ["algorithm," + ",".join(f"{m},{m}_low,{m}_high" for m in aggregates.AGGREGATES)]
        for algo in points:
            cells = []
            for k in range(len(aggregates.AGGREGATES)):
                cells += [repr(points[algo][k]), repr(intervals[algo][0][k]), repr(intervals[algo][1][k])]
            rows.append(algo + "," + ",".join(cells))
        _atomic_write(out / "aggregates.csv", "\n".join(rows) + "\n")


def _normalised_scores(runs, metric: str) -> dict[str, np.ndarray]:
    """``{algorithm: (seeds, tasks)}`` of maximum returns min-max normalised per task, for the aggregates."""
    per_seed = max_returns(runs, metric)
    tasks = list(dict.fromkeys(t for t, _ in per_seed))
    algos = list(dict.fromkeys(a for _, a in per_seed))
    if any((t, a) not in per_seed for t in tasks for a in algos):
        return {}
    n = min(per_seed[(t, a)].n for t in tasks for a in algos)
    out = {a: np.empty((n, len(tasks))) for a in algos}
    for j, t in enumerate(tasks):
        everything = np.concatenate([per_seed[(t, a)].values for a in algos])
        lo, hi = everything.min(), everything.max()
        for a in algos:
            v = np.asarray(per_seed[(t, a)].values[:n])
            out[a][:, j] = 0.0 if hi == lo else (v - lo) / (hi - lo)
    return out


if __name__ == "__main__":
    sys.exit(main())

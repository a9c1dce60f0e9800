"""``troupe-metrics``: the paper's tables, reliability rankings and figures from logs.

troupe-metrics report results/sacred --out report/
troupe-metrics report runs.csv other_tool/ --metric win_rate --format auto

Refused input (a missing path, no runs, an unknown curve, a bad option) ends
with one ``troupe-metrics: error: ...`` line on stderr and exit code 2;
warnings are one ``troupe-metrics: warning: ...`` line each.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

import numpy as np

from troupe_metrics import __version__, aggregates, tables
from troupe_metrics.analysis import METRICS, pairwise_comparisons, reliability_analysis
from troupe_metrics.paper import average_returns, max_returns, normalised_returns
from troupe_metrics.readers import FORMATS, LogFormatError, load_runs
from troupe_metrics.runs import RunSet
from troupe_metrics.writers import _atomic_write, mark_report_folder, write_csv

# the curve the report evaluates unless --metric names one, and its fallback for logs without evaluations
DEFAULT_METRIC, FALLBACK_METRIC = "return", "train_return"


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line that points at ``--help``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}; see '{self.prog} --help'\n")


def _whole_number(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer of at least ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if value < minimum:
            raise argparse.ArgumentTypeError(f"give a whole number >= {minimum}, not {text!r}")
        return value

    return parse


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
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
        "(PNG, PDF) to --out. The search skips --out and earlier reports' folders.",
    )
    report.add_argument("paths", nargs="+", metavar="PATH", help="log files or folders (searched recursively)")
    report.add_argument("--format", default="auto", choices=FORMATS, help="log format (default: detect per file)")
    report.add_argument("--out", type=Path, help="folder for the tables and figures (default: print only)")
    report.add_argument(
        "--metric",
        help=f"curve to evaluate, e.g. win_rate (default: {DEFAULT_METRIC}, the evaluation return; "
        f"{FALLBACK_METRIC}, the training return, where no run has one)",
    )
    report.add_argument("--algorithm", help="algorithm name for logs that do not record one (SB3, TensorBoard)")
    report.add_argument("--task", help="task name for logs that do not record one")
    report.add_argument("--decimals", type=_whole_number(0), default=2, help="decimals in the tables (default: 2)")
    report.add_argument(
        "--bootstrap", type=_whole_number(1), default=1000, help="bootstrap resamples for intervals (default: 1000)"
    )
    report.add_argument("--seed", type=_whole_number(0), default=0, help="seed of every random result (default: 0)")
    report.add_argument("--no-figures", action="store_true", help="skip the figures (no matplotlib needed)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (2 for refused input, with one line on stderr)."""
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            return _report(args)
        except (LogFormatError, ValueError, KeyError, OSError) as err:
            print(f"troupe-metrics: error: {_message(err)}", file=sys.stderr)
            return 2


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"troupe-metrics: warning: {message}", file=sys.stderr)


def _message(err: Exception) -> str:
    if isinstance(err, OSError) and err.filename:
        return f"{err.filename}: {err.strerror}; check the path and its permissions"
    return str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)


def _report(args: argparse.Namespace) -> int:
    out = _check_out(args.out, args.paths)
    excluded = [] if out is None else [out]
    found = load_runs(args.paths, args.format, algorithm=args.algorithm, task=args.task, exclude=excluded)
    metric = _choose_metric(found, args.metric)
    runs = found.filter(lambda r: metric in r.curves)
    if len(runs) < len(found):
        left_out = [r.source for r in found if metric not in r.curves]
        more = f" and {len(left_out) - 3} more" if len(left_out) > 3 else ""
        print(
            f"({len(left_out)} of {len(found)} runs have no {metric!r} curve and are left out: "
            f"{', '.join(left_out[:3])}{more})"
        )
    print(f"{len(runs)} runs: {len(runs.algorithms)} algorithms x {len(runs.tasks)} tasks, curve {metric!r}\n")
    maximum = max_returns(runs, metric)
    average = average_returns(runs, metric)
    normalised = normalised_returns(runs, metric)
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
            reliability = reliability_analysis(runs, metric, n_bootstrap=args.bootstrap, seed=args.seed)
        except ValueError as err:
            print(f"(no reliability ranking: {err})\n")
    comparisons = None
    if reliability is not None:
        print("## Reliability: mean rank per metric (1 = best), 95% bootstrap interval\n")
        print(_ranking_markdown(reliability))
        comparisons = pairwise_comparisons(reliability, n_permutations=args.bootstrap, seed=args.seed)
        print("## Pairwise permutation tests: p-values (* significant after Benjamini-Yekutieli, alpha 0.05)\n")
        print(_comparisons_markdown(comparisons))
    if out is None:
        return 0
    mark_report_folder(out)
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
    write_csv(runs, out / "runs.csv", metrics=[metric])
    figures = not args.no_figures
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print('(figures skipped: matplotlib is missing; pip install "troupe-metrics[plot]")')
            figures = False
    if figures:
        _figures(runs, metric, args, normalised, reliability, out)
    print(f"wrote tables{' and figures' if figures else ''} to {out}/")
    return 0


def _check_out(out: Path | None, paths: Sequence[str]) -> Path | None:
    """``--out``, refused where it is a file or would put the report among the logs it reads."""
    if out is None:
        return None
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file; give a folder for the report")
    for raw in paths:
        path = Path(raw)
        if out.resolve() == path.resolve() or out.resolve() in path.resolve().parents:
            inside = path / "report" if path.is_dir() else path.parent / "report"
            raise ValueError(
                f"--out {out} would mix the report with the logs of {raw}; give it a folder of its own, "
                f"e.g. --out {inside}"
            )
    return out


def _choose_metric(runs: RunSet, requested: str | None) -> str:
    """``requested`` if a run has that curve; without it, ``return``, else (announced) ``train_return``."""
    names = sorted({name for run in runs for name in run.curves})
    wanted = [requested] if requested is not None else [DEFAULT_METRIC, FALLBACK_METRIC]
    chosen = next((name for name in wanted if name in names), None)
    if chosen is None:
        missing = " or ".join(repr(name) for name in wanted)
        raise ValueError(f"no run has a {missing} curve; give --metric one the runs have: {', '.join(names)}")
    if chosen == FALLBACK_METRIC and requested is None:
        smoothed = "rollout/ep_rew_mean"
        hint = f", e.g. {smoothed} (SB3's mean of the last 100 episodes)" if smoothed in names else ""
        print(
            f"(no run has an evaluation {DEFAULT_METRIC!r} curve, as SB3 without an EvalCallback: the report uses "
            f"{FALLBACK_METRIC!r}, the returns of the training episodes (SB3: the Monitor's, else {smoothed}); "
            f"--metric picks another curve{hint})"
        )
    return chosen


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


def _figures(runs, metric: str, args, normalised, reliability, out: Path) -> None:
    from troupe_metrics import figures

    for task in runs.tasks:
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in task)
        for suffix in ("png", "pdf"):
            figures.training_curves(runs, task, metric, out / f"curves_{safe}.{suffix}")
    for suffix in ("png", "pdf"):
        figures.normalised_returns_bars(normalised, out / f"normalised_returns.{suffix}")
    if reliability is not None:
        for suffix in ("png", "pdf"):
            figures.ranking_bars(reliability.mean_ranks, reliability.intervals, out / f"reliability_ranks.{suffix}")
    scores = _normalised_scores(runs, metric)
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
            figures.interval_plot(
                points, intervals, list(aggregates.AGGREGATES), out / f"aggregates.{suffix}", xlabel=_SCORE_LABEL
            )
            figures.performance_profile_plot(taus, profiles, bands, out / f"performance_profiles.{suffix}")
        rows = ["algorithm," + ",".join(f"{m},{m}_low,{m}_high" for m in aggregates.AGGREGATES)]
        for algo in points:
            cells = []
            for k in range(len(aggregates.AGGREGATES)):
                cells += [repr(points[algo][k]), repr(intervals[algo][0][k]), repr(intervals[algo][1][k])]
            rows.append(algo + "," + ",".join(cells))
        _atomic_write(out / "aggregates.csv", "\n".join(rows) + "\n")


_SCORE_LABEL = "normalised max return"  # max returns min-max normalised per task (_normalised_scores)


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

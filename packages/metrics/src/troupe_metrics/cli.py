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

from troupe_metrics import __version__
from troupe_metrics.html_report import write_html
from troupe_metrics.readers import FORMATS, DroppedInputWarning, LogFormatError, load_runs
from troupe_metrics.report import build_report, print_report, write_report
from troupe_metrics.runs import RunSet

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
        "(PNG, PDF) and index.html, one page with all of them, to --out. The search skips --out and earlier "
        "reports' folders.",
    )
    report.add_argument("paths", nargs="+", metavar="PATH", help="log files or folders (searched recursively)")
    report.add_argument("--format", default="auto", choices=FORMATS, help="log format (default: detect per file)")
    report.add_argument("--out", type=Path, help="folder for the tables and figures (default: print only)")
    report.add_argument(
        "--metric",
        help=f"curve to evaluate, e.g. win_rate (default: {DEFAULT_METRIC}, the evaluation return; "
        f"{FALLBACK_METRIC}, the training return, where no run has one)",
    )
    report.add_argument(
        "--algorithm",
        action="append",
        metavar="NAME|FOLDER=NAME",
        help="algorithm name for logs that do not record one (SB3, TensorBoard): NAME for every run, or "
        "FOLDER=NAME (repeatable) for the runs under a folder of that name, e.g. --algorithm a2c_eval=a2c",
    )
    report.add_argument("--task", action="append", metavar="NAME|FOLDER=NAME", help="task name, as --algorithm")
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
    dropped: list[str] = []

    def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"troupe-metrics: warning: {message}", file=sys.stderr)
        if issubclass(category, DroppedInputWarning):
            dropped.append(str(message))  # counted and listed in the report

    with warnings.catch_warnings():
        warnings.simplefilter("always", DroppedInputWarning)
        warnings.showwarning = show_warning
        try:
            return _report(args, dropped)
        except (LogFormatError, ValueError, KeyError, OSError) as err:
            print(f"troupe-metrics: error: {_message(err)}", file=sys.stderr)
            return 2


def _message(err: Exception) -> str:
    if isinstance(err, OSError) and err.filename:
        return f"{err.filename}: {err.strerror}; check the path and its permissions"
    return str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)


def _report(args: argparse.Namespace, dropped: list[str]) -> int:
    out = _check_out(args.out, args.paths)
    excluded = [] if out is None else [out]
    found = load_runs(
        args.paths,
        args.format,
        algorithm=_names(args.algorithm, "algorithm"),
        task=_names(args.task, "task"),
        exclude=excluded,
    )
    metric = _choose_metric(found, args.metric)
    runs = found.filter(lambda r: metric in r.curves)
    notes = []
    if len(runs) < len(found):
        left_out = [r.source for r in found if metric not in r.curves]
        more = f" and {len(left_out) - 3} more" if len(left_out) > 3 else ""
        notes.append(
            f"{len(left_out)} of {len(found)} runs have no {metric!r} curve and are left out: "
            f"{', '.join(left_out[:3])}{more}"
        )
        print(f"({notes[-1]})")
    print(f"{len(runs)} runs: {len(runs.algorithms)} algorithms x {len(runs.tasks)} tasks, curve {metric!r}\n")
    report = build_report(runs, metric, n_bootstrap=args.bootstrap, seed=args.seed, notes=notes, dropped=dropped)
    print_report(report, decimals=args.decimals)
    if out is None:
        return 0
    figures = write_report(report, out, decimals=args.decimals, figures=not args.no_figures)
    write_html(report, out, decimals=args.decimals)
    print(f"wrote tables{' and figures' if figures else ''} to {out}/ (open {out / 'index.html'})")
    return 0


def _names(given: list[str] | None, key: str) -> str | dict[str, str] | None:
    """``--algorithm NAME`` (every run) or ``--algorithm FOLDER=NAME ...`` (the runs under each folder)."""
    if not given:
        return None
    pairs = [g for g in given if "=" in g]
    if not pairs:
        if len(given) > 1:
            raise ValueError(f"--{key} names one {key} for every run, or FOLDER=NAME pairs; got {given}")
        return given[0]
    if len(pairs) < len(given):
        raise ValueError(f"--{key}: give either one NAME or only FOLDER=NAME pairs, not both ({given})")
    mapping = {}
    for pair in pairs:
        folder, _, name = pair.partition("=")
        if not folder or not name:
            raise ValueError(f"--{key} {pair!r}: give FOLDER=NAME, e.g. --{key} a2c_eval=a2c")
        mapping[folder] = name
    return mapping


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


if __name__ == "__main__":
    sys.exit(main())

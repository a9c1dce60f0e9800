"""What ``troupe-metrics report`` computes, prints and writes: one :class:`Report` built once.

:func:`build_report` computes the tables, the reliability ranking and tests
and the aggregates, and collects the notes a reader must see: names that were
guessed, logs that were left out, results computed on fewer tasks or seeds
than were read.  :func:`print_report` shows it as Markdown; :func:`write_report`
writes its files and figures, and :mod:`troupe_metrics.html_report` the page that shows them.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from troupe_metrics import aggregates, tables
from troupe_metrics.analysis import METRICS, ReliabilityResult, Tested, pairwise_comparisons, reliability_analysis
from troupe_metrics.paper import Estimate, average_returns, max_returns, normalised_returns
from troupe_metrics.runs import RunSet
from troupe_metrics.writers import _atomic_write, mark_report_folder, write_csv

SCORE_LABEL = "normalised max return"  # max returns min-max normalised per task (_aggregate_scores)
TAUS = np.linspace(0.0, 1.0, 51)


@dataclass
class Aggregates:
    """rliable's aggregates of the normalised maximum returns, and on what they were computed."""

    tasks: list[str]
    n_seeds: int
    points: dict[str, np.ndarray]
    intervals: dict[str, np.ndarray]
    profiles: dict[str, np.ndarray]
    bands: dict[str, np.ndarray]


@dataclass
class Report:
    runs: RunSet
    metric: str
    maximum: dict[tuple[str, str], Estimate]
    average: dict[tuple[str, str], Estimate]
    normalised: dict[tuple[str, str], Estimate]
    reliability: ReliabilityResult | None = None
    comparisons: dict[str, list[Tested]] | None = None
    aggregates: Aggregates | None = None
    notes: list[str] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)  # warnings about logs left out, one per log
    figures: list[tuple[str, str]] = field(default_factory=list)  # (file name, caption) of the PNGs written


def build_report(runs: RunSet, metric: str, n_bootstrap: int = 1000, seed: int = 0, notes=(), dropped=()) -> Report:
    """Every table and statistic of the report on ``runs`` (which all have the curve ``metric``)."""
    report = Report(
        runs,
        metric,
        max_returns(runs, metric),
        average_returns(runs, metric),
        normalised_returns(runs, metric),
        notes=list(notes),
        dropped=list(dropped),
    )
    for run in runs:
        for guess in run.guessed:
            report.notes.append(f"{run.source}: guessed the {guess}; --algorithm / --task FOLDER=NAME set it")
    shared, missing = _shared_tasks(report.maximum)
    if len(runs.algorithms) >= 2 and not shared:
        report.notes.append(f"no reliability ranking: no task has every algorithm ({missing})")
    elif len(runs.algorithms) >= 2:
        if missing:
            report.notes.append(
                f"the reliability ranking uses the {len(shared)} of {len(runs.tasks)} tasks every algorithm has "
                f"({', '.join(shared)}): {missing}"
            )
        try:
            report.reliability = reliability_analysis(
                runs.filter(task=shared), metric, n_bootstrap=n_bootstrap, seed=seed
            )
        except ValueError as err:
            report.notes.append(f"no reliability ranking: {err}")
    if report.reliability is not None:
        report.comparisons = pairwise_comparisons(report.reliability, n_permutations=n_bootstrap, seed=seed)
    report.aggregates = _aggregates(report, n_bootstrap, seed)
    return report


def _aggregates(report: Report, n_bootstrap: int, seed: int) -> Aggregates | None:
    scores, tasks, n = _aggregate_scores(report)
    if not scores:
        return None
    points, intervals = aggregates.interval_estimates(
        scores, lambda s: [f(s) for f in aggregates.AGGREGATES.values()], reps=n_bootstrap, seed=seed
    )
    profiles, bands = aggregates.performance_profiles(scores, TAUS, reps=n_bootstrap, seed=seed)
    return Aggregates(tasks, n, points, intervals, profiles, bands)


def _aggregate_scores(report: Report) -> tuple[dict[str, np.ndarray], list[str], int]:
    """``{algorithm: (seeds, tasks)}`` of max returns min-max normalised per task, on the tasks all share.

    Where algorithms lack tasks, or cells hold different numbers of seeds, a
    note says what the aggregates leave out.
    """
    per_seed = report.maximum
    tasks = list(dict.fromkeys(t for t, _ in per_seed))
    algos = list(dict.fromkeys(a for _, a in per_seed))
    shared, missing = _shared_tasks(per_seed)
    if missing:
        if not shared:
            report.notes.append(f"aggregates and performance profiles skipped: no task has every algorithm ({missing})")
            return {}, [], 0
        report.notes.append(
            f"aggregates and performance profiles use the {len(shared)} of {len(tasks)} tasks every algorithm has "
            f"({', '.join(shared)}): {missing}"
        )
    n = min(per_seed[(t, a)].n for t in shared for a in algos)
    if any(per_seed[(t, a)].n != n for t in shared for a in algos):
        report.notes.append(
            f"aggregates and performance profiles take the first {n} seeds of each task and algorithm "
            "(rliable's scores are seeds x tasks, so every cell needs as many)"
        )
    out = {a: np.empty((n, len(shared))) for a in algos}
    for j, t in enumerate(shared):
        everything = np.concatenate([per_seed[(t, a)].values for a in algos])
        lo, hi = everything.min(), everything.max()
        for a in algos:
            v = np.asarray(per_seed[(t, a)].values[:n])
            out[a][:, j] = 0.0 if hi == lo else (v - lo) / (hi - lo)
    return out, shared, n


def _shared_tasks(cells: dict[tuple[str, str], Estimate]) -> tuple[list[str], str]:
    """The tasks every algorithm has, and what the others lack ("" if nothing)."""
    tasks = list(dict.fromkeys(t for t, _ in cells))
    algos = list(dict.fromkeys(a for _, a in cells))
    shared = [t for t in tasks if all((t, a) in cells for a in algos)]
    lacking = {a: [t for t in tasks if (t, a) not in cells] for a in algos}
    return shared, "; ".join(f"{a} has no {', '.join(ts)}" for a, ts in lacking.items() if ts)


# ----------------------------------------------------------------- tables as rows
def ranking_rows(result: ReliabilityResult) -> tuple[list[str], list[list[str]]]:
    metrics = [m for m in METRICS if m in result.mean_ranks]
    algos = list(result.mean_ranks[metrics[0]])
    rows = []
    for a in algos:
        cells = [a]
        for m in metrics:
            lo, hi = result.intervals[m][a]
            cells.append(f"{result.mean_ranks[m][a]:.2f} [{lo:.2f}, {hi:.2f}]")
        rows.append(cells)
    return ["algorithm", *metrics], rows


def comparison_rows(comparisons: dict[str, list[Tested]]) -> tuple[list[str], list[list[str]]]:
    metrics = [m for m in METRICS if m in comparisons]
    pairs = list(dict.fromkeys((t.comparison.first, t.comparison.second) for m in metrics for t in comparisons[m]))
    rows = []
    for pair in pairs:
        cells = [f"{pair[0]} vs {pair[1]}"]
        for m in metrics:
            hit = [t for t in comparisons[m] if (t.comparison.first, t.comparison.second) == pair]
            cells.append("n/a" if not hit else f"{hit[0].comparison.p_value:.3f}{'*' if hit[0].significant else ''}")
        rows.append(cells)
    return ["pair", *metrics], rows


def aggregate_rows(result: Aggregates) -> tuple[list[str], list[list[str]]]:
    names = list(aggregates.AGGREGATES)
    rows = []
    for algo, point in result.points.items():
        lo, hi = result.intervals[algo]
        rows.append([algo, *(f"{point[k]:.3f} [{lo[k]:.3f}, {hi[k]:.3f}]" for k in range(len(names)))])
    return ["algorithm", *names], rows


def run_rows(runs: RunSet, metric: str) -> tuple[list[str], list[list[str]]]:
    rows = []
    for run in runs:
        curve = run.curve(metric)
        rows.append(
            [run.algorithm, run.task, str(run.seed), run.config_id, f"{len(curve)}", f"{curve.steps[-1]:g}", run.source]
        )
    return ["algorithm", "task", "seed", "config", "evaluations", "last step", "source"], rows


def aggregates_csv(result: Aggregates) -> str:
    """``algorithm, <aggregate>, <aggregate>_low, <aggregate>_high, ...`` as plain numbers."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["algorithm", *(f"{m}{s}" for m in aggregates.AGGREGATES for s in ("", "_low", "_high"))])
    for algo, point in result.points.items():
        lo, hi = result.intervals[algo]
        cells = []
        for k in range(len(aggregates.AGGREGATES)):
            cells += [repr(float(point[k])), repr(float(lo[k])), repr(float(hi[k]))]
        writer.writerow([algo, *cells])
    return buffer.getvalue()


# ----------------------------------------------------------------- output
TITLES = {"max_returns": "Maximum returns (Table 3)", "average_returns": "Average returns (Table 4)"}


def print_report(report: Report, decimals: int = 2) -> None:
    for name, estimates in (("max_returns", report.maximum), ("average_returns", report.average)):
        print(f"## {TITLES[name]}\n")
        print(tables.to_markdown(estimates, decimals=decimals))
    if report.reliability is not None:
        print("## Reliability: mean rank per metric (1 = best), 95% bootstrap interval\n")
        print(tables.markdown_grid(*ranking_rows(report.reliability)))
        print("## Pairwise permutation tests: p-values (* significant after Benjamini-Yekutieli, alpha 0.05)\n")
        print(tables.markdown_grid(*comparison_rows(report.comparisons)))
    if report.aggregates is not None:
        print(f"## Aggregates of the {SCORE_LABEL} (rliable), 95% stratified bootstrap interval\n")
        print(tables.markdown_grid(*aggregate_rows(report.aggregates)))
    if report.notes or report.dropped:
        print("## Notes\n")
        if report.dropped:
            print(f"* {len(report.dropped)} log(s) left out (warnings on stderr name each)")
        for note in report.notes:
            print(f"* {note}")
        print()


def write_report(report: Report, out: Path, decimals: int = 2, figures: bool = True) -> bool:
    """Write every table and the figures (if ``figures`` and matplotlib is there); returns whether it drew them.

    ``index.html`` comes after, from :func:`troupe_metrics.html_report.write_html`, which shows these files.
    """
    mark_report_folder(out)
    for name, estimates in (("max_returns", report.maximum), ("average_returns", report.average)):
        _atomic_write(out / f"{name}.md", tables.to_markdown(estimates, decimals=decimals))
        _atomic_write(
            out / f"{name}.tex", tables.to_latex(estimates, decimals=decimals, caption=name.replace("_", " "))
        )
        _atomic_write(out / f"{name}.csv", tables.to_csv(estimates))
    _atomic_write(out / "normalised_returns.csv", tables.to_csv(report.normalised))
    if report.reliability is not None:
        text = tables.markdown_grid(*ranking_rows(report.reliability))
        _atomic_write(out / "reliability.md", text + "\n" + tables.markdown_grid(*comparison_rows(report.comparisons)))
    if report.aggregates is not None:
        _atomic_write(out / "aggregates.csv", aggregates_csv(report.aggregates))
    write_csv(report.runs, out / "runs.csv", metrics=[report.metric])
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            report.notes.append('figures skipped: matplotlib is missing; pip install "troupe-metrics[plot]"')
            print(f"({report.notes[-1]})")
            figures = False
    if figures:
        _figures(report, out)
    return figures


def _figures(report: Report, out: Path) -> None:
    from troupe_metrics import figures

    def save(make, name: str, caption: str) -> None:
        figures.save(make(), out / f"{name}.png", out / f"{name}.pdf")
        report.figures.append((f"{name}.png", caption))

    for task in report.runs.tasks:
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in task)
        save(
            lambda task=task: figures.training_curves(report.runs, task, report.metric),
            f"curves_{safe}",
            f"training curves on {task}: mean over seeds, shaded ± one standard deviation",
        )
    save(lambda: figures.normalised_returns_bars(report.normalised), "normalised_returns", "normalised returns")
    if report.reliability is not None:
        rel = report.reliability
        save(lambda: figures.ranking_bars(rel.mean_ranks, rel.intervals), "reliability_ranks", "reliability mean ranks")
    if report.aggregates is not None:
        agg = report.aggregates
        save(
            lambda: figures.interval_plot(agg.points, agg.intervals, list(aggregates.AGGREGATES), xlabel=SCORE_LABEL),
            "aggregates",
            f"aggregates of the {SCORE_LABEL}, 95% intervals",
        )
        save(
            lambda: figures.performance_profile_plot(TAUS, agg.profiles, agg.bands),
            "performance_profiles",
            "performance profiles, 95% bands",
        )

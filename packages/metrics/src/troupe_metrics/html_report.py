"""``index.html`` of a report folder: one self-contained page, readable from disk.

Everything is in the page or beside it: inline CSS, no script, no font or
style sheet from a network, figures linked by relative paths (``curves_x.png``),
so the folder can be copied, zipped or served anywhere.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import NamedTuple

from troupe_metrics import __version__, tables
from troupe_metrics.report import TITLES, Report, aggregate_rows, comparison_rows, ranking_rows, run_rows
from troupe_metrics.runs import Run
from troupe_metrics.writers import _atomic_write


class Section(NamedTuple):
    """A section that a caller adds to the page, before its tables: ``body`` is HTML, written by the caller."""

    anchor: str
    title: str
    body: str


def write_html(report: Report, out: Path, decimals: int = 2, **page: object) -> Path:
    """Write ``out/index.html`` after :func:`~troupe_metrics.report.write_report` wrote what it links to;
    ``page`` takes :func:`render`'s keyword arguments."""
    return _atomic_write(Path(out) / "index.html", render(report, decimals, **page))  # type: ignore[arg-type]


STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 72rem; padding: 0 1rem; color: #222; }
table { border-collapse: collapse; margin: 0.5rem 0 1.5rem; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.6rem; text-align: left; }
th { background: #f3f3f3; }
figure { display: inline-block; margin: 0.5rem 1rem 1rem 0; vertical-align: top; }
figure img { max-width: 34rem; max-height: 24rem; border: 1px solid #ddd; }
figcaption { font-size: 0.85rem; color: #555; }
.notes li { margin-bottom: 0.3rem; }
code { background: #f3f3f3; padding: 0 0.2rem; }
"""


def render(
    report: Report,
    decimals: int = 2,
    *,
    title: str = "troupe-metrics report",
    sections: Sequence[Section] = (),
    run_link: Callable[[Run], str | None] | None = None,
) -> str:
    """The page for ``report`` (its figures must already be written beside it).

    A tool that builds on troupe-metrics (troupe-study) gives its own
    ``title``, its ``sections`` (placed before the tables, listed in the
    contents) and ``run_link(run)``: the address that a run's source links to
    (``None`` for none).
    """
    e = html.escape
    runs = report.runs
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        '<head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{e(title)}: {e(report.metric)}</title>",
        f"<style>{STYLE}</style></head>",
        "<body>",
        f"<h1>{e(title)}</h1>",
        f"<p>{len(runs)} runs: {len(runs.algorithms)} algorithms x {len(runs.tasks)} tasks, curve "
        f"<code>{e(report.metric)}</code>. Written by troupe-metrics {e(__version__)} on "
        f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC.</p>",
        _contents(report, sections),
    ]
    if report.notes or report.dropped:
        parts.append('<h2 id="notes">Notes on the input</h2><ul class="notes">')
        if report.dropped:
            parts.append(f"<li>{len(report.dropped)} log(s) left out:<ul>")
            parts += [f"<li>{e(text)}</li>" for text in report.dropped]
            parts.append("</ul></li>")
        parts += [f"<li>{e(note)}</li>" for note in report.notes]
        parts.append("</ul>")
    for section in sections:
        parts += [f'<h2 id="{e(section.anchor)}">{e(section.title)}</h2>', section.body]
    parts.append('<h2 id="tables">Tables</h2>')
    for name, estimates in (("max_returns", report.maximum), ("average_returns", report.average)):
        parts.append(f'<h3 id="{name}">{e(TITLES[name])}</h3>')
        parts.append(tables.to_html(estimates, decimals=decimals))
        parts.append(_downloads(name, ("md", "tex", "csv")))
    parts.append('<h3 id="normalised_returns">Normalised average returns per environment</h3>')
    parts.append(tables.to_html(report.normalised, decimals=decimals, row_label="environment"))
    if report.reliability is not None:
        parts.append('<h3 id="reliability">Reliability: mean rank per metric (1 = best), 95% bootstrap interval</h3>')
        parts.append(tables.html_grid(*ranking_rows(report.reliability)))
        parts.append(
            "<h3>Pairwise permutation tests: p-values (* significant after Benjamini-Yekutieli, alpha 0.05)</h3>"
        )
        parts.append(tables.html_grid(*comparison_rows(report.comparisons)))
    if report.aggregates is not None:
        agg = report.aggregates
        parts.append('<h3 id="aggregates">Aggregates of the normalised max return (rliable), 95% interval</h3>')
        parts.append(f"<p>On {len(agg.tasks)} task(s) and {agg.n_seeds} seed(s) per task and algorithm.</p>")
        parts.append(tables.html_grid(*aggregate_rows(agg)))
        parts.append(_downloads("aggregates", ("csv",)))
    if report.figures:
        parts.append('<h2 id="figures">Figures</h2>')
        for name, caption in report.figures:
            pdf = name.rsplit(".", 1)[0] + ".pdf"
            parts.append(
                f'<figure><a href="{e(pdf)}"><img src="{e(name)}" alt="{e(caption)}"></a>'
                f'<figcaption>{e(caption)} (<a href="{e(pdf)}">PDF</a>)</figcaption></figure>'
            )
    parts.append(f'<h2 id="runs">Runs read ({len(runs)})</h2>')
    header, rows = run_rows(runs, report.metric)
    links = {}
    if run_link is not None:
        for i, run in enumerate(runs):
            address = run_link(run)
            if address is not None:
                links[i, len(header) - 1] = address
    parts.append(tables.html_grid(header, rows, links=links))
    parts.append('<p>Their curves: <a href="runs.csv">runs.csv</a>.</p>')
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


def _contents(report: Report, sections: Sequence[Section]) -> str:
    links = [(s.anchor, s.title) for s in sections] + [("tables", "tables")]
    if report.notes or report.dropped:
        links.insert(0, ("notes", "notes on the input"))
    if report.figures:
        links.append(("figures", "figures"))
    links.append(("runs", "runs read"))
    return "<p>" + " | ".join(f'<a href="#{anchor}">{text}</a>' for anchor, text in links) + "</p>"


def _downloads(name: str, suffixes: tuple[str, ...]) -> str:
    return "<p>" + ", ".join(f'<a href="{name}.{s}">{name}.{s}</a>' for s in suffixes) + "</p>"

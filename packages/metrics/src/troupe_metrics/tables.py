"""Results tables in the layout of the paper's Tables 3 and 4, as Markdown, LaTeX, HTML and CSV.

Tasks are rows, algorithms columns, cells ``mean ± std``; the best mean of
each row is bold (every tied best).  ``estimates`` is what
:func:`~troupe_metrics.paper.max_returns` or ``average_returns`` return.

A cell of one seed has no spread to show: it reads ``0.93 (n = 1)``, not
``0.93 ± 0.00``.  Where the cells of a table hold different numbers of seeds,
every cell gives its ``n``.
"""

from __future__ import annotations

import csv
import html
import io
from collections.abc import Mapping, Sequence

from troupe_metrics.paper import Estimate

Table = Mapping[tuple[str, str], Estimate]


def _layout(estimates: Table, algorithms: Sequence[str] | None, tasks: Sequence[str] | None):
    algos = list(algorithms) if algorithms else list(dict.fromkeys(a for _, a in estimates))
    rows = list(tasks) if tasks else list(dict.fromkeys(t for t, _ in estimates))
    return rows, algos


def _best(estimates: Table, task: str, algos: Sequence[str], bigger_is_better: bool) -> set[str]:
    present = {a: estimates[(task, a)].mean for a in algos if (task, a) in estimates}
    if not present:
        return set()
    target = max(present.values()) if bigger_is_better else min(present.values())
    return {a for a, v in present.items() if abs(v - target) <= 1e-12 * max(1.0, abs(target))}


def _cell(e: Estimate | None, decimals: int, show_n: bool, pm: str = "±") -> str:
    if e is None:
        return "-"
    if e.n == 1:
        return f"{e.mean:.{decimals}f} (n = 1)"
    text = f"{e.mean:.{decimals}f} {pm} {e.std:.{decimals}f}"
    return f"{text} (n = {e.n})" if show_n else text


def _grid(
    estimates: Table, algorithms, tasks, decimals: int, bigger_is_better: bool, pm: str = "±"
) -> tuple[list[str], list[str], list[list[tuple[str, bool]]]]:
    """``(row names, algorithms, cells)``, each cell ``(text, is best)``."""
    rows, algos = _layout(estimates, algorithms, tasks)
    show_n = len({e.n for e in estimates.values()}) > 1
    cells = []
    for task in rows:
        best = _best(estimates, task, algos, bigger_is_better)
        cells.append([(_cell(estimates.get((task, a)), decimals, show_n, pm), a in best) for a in algos])
    return rows, algos, cells


def to_markdown(
    estimates: Table,
    algorithms: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
    decimals: int = 2,
    bigger_is_better: bool = True,
) -> str:
    rows, algos, cells = _grid(estimates, algorithms, tasks, decimals, bigger_is_better)
    body = [[f"**{text}**" if best else text for text, best in row] for row in cells]
    return markdown_grid(["task", *algos], [[task, *row] for task, row in zip(rows, body)])


def markdown_grid(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table of plain cells."""
    lines = ["| " + " | ".join(header) + " |", "|---|" + "---|" * (len(header) - 1)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def html_grid(
    header: Sequence[str],
    rows: Sequence[Sequence[str]],
    bold: set[tuple[int, int]] = frozenset(),
    links: Mapping[tuple[int, int], str] | None = None,
) -> str:
    """An HTML ``<table>`` of plain cells (escaped); ``bold`` holds ``(row, column)`` of cells to strengthen,
    ``links`` maps ``(row, column)`` to the address that cell links to."""
    out = ["<table>", "<thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr></thead>"]
    out.append("<tbody>")
    for i, row in enumerate(rows):
        cells = []
        for j, text in enumerate(row):
            inner = html.escape(str(text))
            if links and (i, j) in links:
                inner = f'<a href="{html.escape(links[i, j])}">{inner}</a>'
            cells.append(f"<td><strong>{inner}</strong></td>" if (i, j) in bold else f"<td>{inner}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out += ["</tbody>", "</table>"]
    return "\n".join(out) + "\n"


def to_html(
    estimates: Table,
    algorithms: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
    decimals: int = 2,
    bigger_is_better: bool = True,
    row_label: str = "task",
) -> str:
    rows, algos, cells = _grid(estimates, algorithms, tasks, decimals, bigger_is_better)
    bold = {(i, j + 1) for i, row in enumerate(cells) for j, (_, best) in enumerate(row) if best}
    body = [[task, *(text for text, _ in row)] for task, row in zip(rows, cells)]
    return html_grid([row_label, *algos], body, bold)


def _latex_escape(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("_", r"\_"), ("%", r"\%"), ("&", r"\&"), ("#", r"\#"), ("$", r"\$")):
        text = text.replace(a, b)
    return text


def to_latex(
    estimates: Table,
    algorithms: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
    decimals: int = 2,
    bigger_is_better: bool = True,
    caption: str = "",
) -> str:
    rows, algos, cells = _grid(estimates, algorithms, tasks, decimals, bigger_is_better, pm="$\\pm$")
    out = [r"\begin{table}[t]", r"\centering"]
    if caption:
        out.append(rf"\caption{{{_latex_escape(caption)}}}")
    out += [r"\begin{tabular}{l" + "c" * len(algos) + "}", r"\toprule"]
    out.append("Task & " + " & ".join(_latex_escape(a) for a in algos) + r" \\")
    out.append(r"\midrule")
    for task, row in zip(rows, cells):
        texts = [rf"\textbf{{{text}}}" if best else text for text, best in row]
        out.append(_latex_escape(task) + " & " + " & ".join(texts) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(out) + "\n"


def to_csv(estimates: Table, algorithms: Sequence[str] | None = None, tasks: Sequence[str] | None = None) -> str:
    """Long CSV: ``task, algorithm, mean, std, n, config_id, step``."""
    rows, algos = _layout(estimates, algorithms, tasks)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["task", "algorithm", "mean", "std", "n", "config_id", "step"])
    for task in rows:
        for a in algos:
            e = estimates.get((task, a))
            if e is not None:
                writer.writerow(
                    [task, a, repr(e.mean), repr(e.std), e.n, e.config_id, "" if e.step is None else repr(e.step)]
                )
    return buffer.getvalue()

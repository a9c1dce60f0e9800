"""Results tables in the layout of the paper's Tables 3 and 4.

Tasks are rows, algorithms columns, cells ``mean ± std``; the best mean of
each row is bold (every tied best).  ``estimates`` is what
:func:`~troupe_metrics.paper.max_returns` or ``average_returns`` return.
"""

from __future__ import annotations

import csv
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


def _cell(e: Estimate | None, decimals: int) -> str:
    return "-" if e is None else f"{e.mean:.{decimals}f} ± {e.std:.{decimals}f}"


def to_markdown(
    estimates: Table,
    algorithms: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
    decimals: int = 2,
    bigger_is_better: bool = True,
) -> str:
    rows, algos = _layout(estimates, algorithms, tasks)
    lines = ["| task | " + " | ".join(algos) + " |", "|---|" + "---|" * len(algos)]
    for task in rows:
        best = _best(estimates, task, algos, bigger_is_better)
        cells = []
        for a in algos:
            text = _cell(estimates.get((task, a)), decimals)
            cells.append(f"**{text}**" if a in best else text)
        lines.append(f"| {task} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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
    rows, algos = _layout(estimates, algorithms, tasks)
    out = [r"\begin{table}[t]", r"\centering"]
    if caption:
        out.append(rf"\caption{{{_latex_escape(caption)}}}")
    out += [r"\begin{tabular}{l" + "c" * len(algos) + "}", r"\toprule"]
    out.append("Task & " + " & ".join(_latex_escape(a) for a in algos) + r" \\")
    out.append(r"\midrule")
    for task in rows:
        best = _best(estimates, task, algos, bigger_is_better)
        cells = []
        for a in algos:
            e = estimates.get((task, a))
            text = "-" if e is None else f"{e.mean:.{decimals}f} $\\pm$ {e.std:.{decimals}f}"
            cells.append(rf"\textbf{{{text}}}" if a in best else text)
        out.append(_latex_escape(task) + " & " + " & ".join(cells) + r" \\")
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

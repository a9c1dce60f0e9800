"""The study's report: troupe-metrics' report of its runs, plus the study's own sections.

``report/`` holds troupe-metrics' tables (Table 3 with the re-evaluated
returns, the average returns of Table 4), figures (curves, normalised returns
per family, reliability ranks, rliable aggregates) and, where troupe-metrics
has it, ``index.html``; the study adds ``table3_vs_paper.{md,csv}`` (the 2020
paper's values beside ours, with the difference), ``table3_ci95.md`` (95 %
intervals and t-tests, ``report.interval: ci95``), ``selected_configs.md``,
``search.md`` and ``failed_runs.md``, and the same sections on the page.
``results/`` holds the long CSV and the marl-eval JSON of every evaluation.
"""

from __future__ import annotations

import csv
import html
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from troupe_baselines.study.presets import data_file
from troupe_baselines.study.selection import run_id, study_runs, with_reevaluations
from troupe_baselines.study.yaml_lines import StudyError

EVALUATIONS = ("return", "win_rate")  # the curves of results/ (progress.csv's wall-clock values are left out)


def paper_values() -> dict[tuple[str, str], tuple[str, float, float]]:
    """``{(task, algorithm): (metric, mean, std)}`` of the 2020 paper's Table 3."""
    text = data_file("paper-2020-table3.csv").read_text()
    rows = csv.DictReader(line for line in text.splitlines() if not line.startswith("#"))
    return {(r["task"], r["algorithm"]): (r["metric"], float(r["mean"]), float(r["std"])) for r in rows}


def versus_paper(maximum: dict, win_rates: dict) -> tuple[list[str], list[list[str]], set[tuple[int, int]]]:
    """Table 3 cells ``ours (paper; difference)`` where the paper has the task and algorithm; best of ours bold."""
    paper = paper_values()
    tasks = list(dict.fromkeys(t for t, _ in maximum))
    algos = list(dict.fromkeys(a for _, a in maximum))
    rows, bold = [], set()
    for i, task in enumerate(tasks):
        cells = [task]
        means = {a: maximum[(task, a)].mean for a in algos if (task, a) in maximum}
        for j, algo in enumerate(algos):
            ref = paper.get((task, algo))
            ours = (win_rates if ref is not None and ref[0] == "win_rate" else maximum).get((task, algo))
            if ours is None:
                cells.append("-")
                continue
            text = f"{ours.mean:.3g} ± {ours.std:.2g}"
            if ref is not None:
                text += f" (paper {ref[1]:g} ± {ref[2]:g}{'' if ref[0] == 'return' else ', win rate'}; "
                text += f"{'+' if ours.mean >= ref[1] else '-'}{abs(ours.mean - ref[1]):.3g})"
            cells.append(text)
            if means and (task, algo) in maximum and maximum[(task, algo)].mean == max(means.values()):
                bold.add((i, j + 1))
        rows.append(cells)
    return ["task", *algos], rows, bold


def ci95(maximum: dict) -> tuple[list[str], list[list[str]], set[tuple[int, int]]]:
    """The 2021 paper's Table 3: mean and 95 % interval over seeds; best bold, ``*`` where a two-sided
    Welch t-test at 0.05 does not separate a cell from the best."""
    from scipy import stats

    tasks = list(dict.fromkeys(t for t, _ in maximum))
    algos = list(dict.fromkeys(a for _, a in maximum))
    rows, bold = [], set()
    for i, task in enumerate(tasks):
        present = {a: maximum[(task, a)] for a in algos if (task, a) in maximum}
        best = max(present, key=lambda a: present[a].mean)
        cells = [task]
        for j, algo in enumerate(algos):
            e = present.get(algo)
            if e is None:
                cells.append("-")
                continue
            values = np.asarray(e.values)
            half = stats.t.ppf(0.975, e.n - 1) * values.std(ddof=1) / np.sqrt(e.n) if e.n > 1 else float("nan")
            text = f"{e.mean:.3g} ± {half:.2g}"
            if algo == best:
                bold.add((i, j + 1))
            elif e.n > 1 and present[best].n > 1:
                p = stats.ttest_ind(values, present[best].values, equal_var=False).pvalue
                text += "*" if not p < 0.05 else ""
            cells.append(text)
        rows.append(cells)
    return ["task", *algos], rows, bold


def _markdown(header: list[str], rows: list[list[str]], bold: set[tuple[int, int]] = frozenset()) -> str:
    from troupe_metrics import tables

    strong = [[f"**{c}**" if (i, j) in bold else c for j, c in enumerate(r)] for i, r in enumerate(rows)]
    return tables.markdown_grid(header, strong)


def _csv(header: list[str], rows: list[list[Any]]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows([header, *rows])
    return buffer.getvalue()


def study_sections(study_dir: Path, spec: Any, runs: Any, maximum: dict, win_rates: dict) -> list[tuple]:
    """The study's own sections: ``(anchor, title, header, rows, bold, file stem)``."""
    sections = []
    if spec.report["paper"] == "paper-2020":
        sections.append(
            ("vs_paper", "Table 3 beside the 2020 paper's values", *versus_paper(maximum, win_rates), "table3_vs_paper")
        )
    if spec.report["interval"] == "ci95":
        sections.append(
            (
                "ci95",
                "Table 3: 95 % intervals (* not separated from the best, Welch t-test at 0.05)",
                *ci95(maximum),
                "table3_ci95",
            )
        )
    selected = [
        [task, algo, e.config_id, f"{e.step:g}", json.dumps(_hyper(runs, task, algo, e.config_id), sort_keys=True)]
        for (task, algo), e in maximum.items()
    ]
    header = ["task", "algorithm", "config", "step", "hyperparameters (beside the defaults)"]
    title = "Selected configuration and step per task and algorithm"
    sections.append(("selected", title, header, selected, set(), "selected_configs"))
    search_path = study_dir / "search.json"
    if search_path.exists():
        table = json.loads(search_path.read_text())["table"]
        rows = [
            [
                r["family"],
                r["task"],
                r["algorithm"],
                r["config"],
                str(r["seeds"]),
                f"{r['best_mean']:.4g}",
                f"{r['step']:g}",
            ]
            for r in table
        ]
        bold = {(i, 3) for i, r in enumerate(table) if r["selected"]}
        header = ["family", "task", "algorithm", "config", "seeds", "best mean", "step"]
        title = "Hyperparameter search: best mean over seeds per configuration (selected bold)"
        sections.append(("search", title, header, rows, bold, "search"))
    state = json.loads((study_dir / "state.json").read_text()) if (study_dir / "state.json").exists() else {"runs": {}}
    failed = [
        [rid, str(r["attempts"]), r.get("error", "")] for rid, r in state["runs"].items() if r["status"] == "failed"
    ]
    sections.append(
        ("failed", f"Failed runs ({len(failed)})", ["run", "attempts", "error"], failed, set(), "failed_runs")
    )
    return sections


def per_family_reliability(report: Any, out: Path, n_bootstrap: int, figures: bool) -> list[tuple]:
    """Figure 2: the reliability mean ranks per environment family (with 2+ families; one is the whole report's)."""
    from troupe_metrics.analysis import reliability_analysis
    from troupe_metrics.report import ranking_rows

    families = report.runs.group_by("env")
    sections = []
    for family, group in families.items() if len(families) > 1 else ():
        algos = group.algorithms
        tasks = [t for t in group.tasks if all(len(group.filter(task=t, algorithm=a)) for a in algos)]
        if len(algos) < 2 or not tasks:
            continue
        try:
            result = reliability_analysis(group.filter(task=tasks), report.metric, n_bootstrap=n_bootstrap, seed=0)
        except ValueError as err:
            report.notes.append(f"no reliability ranking for {family}: {err}")
            continue
        header, rows = ranking_rows(result)
        title = f"Reliability mean ranks on {family} (1 = best), 95% bootstrap interval"
        sections.append((f"reliability_{family}", title, header, rows, set(), f"reliability_{family}"))
        if figures:
            from troupe_metrics import figures as plots

            plot = plots.ranking_bars(result.mean_ranks, result.intervals)
            plots.save(plot, out / f"reliability_{family}.png", out / f"reliability_{family}.pdf")
            report.figures.append((f"reliability_{family}.png", f"reliability mean ranks on {family} (Figure 2)"))
    return sections


def _hyper(runs: Any, task: str, algo: str, config: str) -> dict[str, Any]:
    for run in runs.filter(task=task, algorithm=algo, config_id=config):
        return json.loads((Path(run.source) / "run.json").read_text())["study"].get("set", {})
    return {}


def write_study_report(study_dir: Path, spec: Any, planned: list[Any], done: dict[str, Any]) -> Path:
    """Write ``results/`` and ``report/`` of the study's finished runs; returns the report folder."""
    from troupe_baselines.common.io import atomic_write_bytes
    from troupe_metrics.paper import win_rates
    from troupe_metrics.report import build_report, print_report, write_report
    from troupe_metrics.writers import write_csv, write_marl_eval

    runs = with_reevaluations(study_dir, study_runs(study_dir), done)
    if not len(runs):
        raise StudyError(f"{study_dir} has no finished run yet; `troupe-study status {study_dir}` says where it is")
    write_csv(runs, study_dir / "results" / "evaluations.csv", metrics=EVALUATIONS)
    finished = {run_id(study_dir, r) for r in runs}
    missing = [r.run_id for r in planned if r.stage == "final" and r.run_id not in finished]
    notes = (
        [
            f"{len(missing)} of the study's {len(planned)} final runs are not finished: {', '.join(missing[:5])}"
            + (" ..." if len(missing) > 5 else "")
        ]
        if missing
        else []
    )
    if done:
        notes.append(
            f"maximum returns: each seed's model at the selected step re-evaluated over "
            f"{spec.reevaluation_episodes} episodes (the paper's protocol)"
        )
    report = build_report(runs, "return", n_bootstrap=spec.report["bootstrap"], seed=0, notes=notes)
    chosen = {(t, a): e.config_id for (t, a), e in report.maximum.items()}  # marl-eval has no configurations:
    selected = runs.filter(lambda r: chosen.get((r.task, r.algorithm)) == r.config_id)  # the selected ones
    write_marl_eval(selected, study_dir / "results" / "marl_eval.json", metrics=EVALUATIONS)
    out = study_dir / "report"
    figures = write_report(report, out)
    wins = win_rates(runs) if any("win_rate" in r.curves for r in runs) else {}
    sections = study_sections(study_dir, spec, runs, report.maximum, wins)
    sections[-1:-1] = per_family_reliability(report, out, spec.report["bootstrap"], figures)
    if figures:
        from troupe_baselines.study.figures import normalised_curves

        report.figures[:0] = normalised_curves(runs, report.maximum, report.metric, out)
    for _anchor, _title, header, rows, bold, stem in sections:
        atomic_write_bytes(out / f"{stem}.md", _markdown(header, rows, bold).encode())
        atomic_write_bytes(out / f"{stem}.csv", _csv(header, rows).encode())
    print_report(report)
    for _anchor, title, header, rows, bold, _stem in sections:
        print(f"## {title}\n\n{_markdown(header, rows, bold)}")
    _write_page(report, sections, out, study_dir, spec.name)
    return out


def _write_page(report: Any, sections: list[tuple], out: Path, study_dir: Path, name: str) -> None:
    """``index.html``: troupe-metrics' page with the study's title and sections, each run read linked to its folder."""
    from troupe_metrics import tables
    from troupe_metrics.html_report import Section, write_html

    parts = []
    for anchor, title, header, rows, bold, stem in sections:
        parts.append(f'<h3 id="{anchor}">{html.escape(title)}</h3>')
        parts.append(tables.html_grid(header, rows, bold) if rows else "<p>None.</p>")
        parts.append(f'<p><a href="{stem}.md">{stem}.md</a>, <a href="{stem}.csv">{stem}.csv</a></p>')
    parts.append(
        '<p>Results of every evaluation: <a href="../results/evaluations.csv">evaluations.csv</a>, '
        '<a href="../results/marl_eval.json">marl_eval.json</a>; run folders under <a href="../runs/">runs/</a>.</p>'
    )
    write_html(
        report,
        out,
        title=f"troupe-study report: {name}",
        sections=[Section("study", "The study", "\n".join(parts))],
        run_link=lambda run: "../" + run_id(study_dir, run) + "/",
    )

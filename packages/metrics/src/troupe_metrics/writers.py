"""Writing runs: long CSV (readable back by the ``csv`` reader) and marl-eval JSON; the report marker.

Files are written atomically: to a temporary file beside the target, then renamed.
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from troupe_metrics.runs import Run

# written into every folder ``troupe-metrics report --out`` fills; run discovery skips such folders
REPORT_MARKER = ".troupe-metrics-report"


def _atomic_write(path: Path, text: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_csv(runs: Iterable[Run], path: str | os.PathLike[str], metrics: Iterable[str] | None = None) -> Path:
    """Long CSV ``algorithm, task, seed, config, env, step, metric, value`` of the chosen curves (all by default)."""
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["algorithm", "task", "seed", "config", "env", "step", "metric", "value"])
    wanted = None if metrics is None else set(metrics)
    for run in runs:
        for name, curve in run.curves.items():
            if wanted is not None and name not in wanted:
                continue
            for step, value in zip(curve.steps, curve.values):
                writer.writerow(
                    [
                        run.algorithm,
                        run.task,
                        run.seed,
                        run.config_id,
                        run.env,
                        repr(float(step)),
                        name,
                        repr(float(value)),
                    ]
                )
    return _atomic_write(Path(path), buffer.getvalue())


def write_marl_eval(
    runs: Iterable[Run], path: str | os.PathLike[str], metrics: Iterable[str] = ("return", "win_rate")
) -> Path:
    """marl-eval JSON (``env -> task -> algorithm -> seed_<n> -> step_<k>``), per-episode lists where known."""
    data: dict = {}
    for run in runs:
        steps: dict[str, dict] = {}
        for metric in metrics:
            if metric not in run.curves:
                continue
            curve, episodes = run.curves[metric], run.episodes.get(metric)
            for k, (step, value) in enumerate(zip(curve.steps, curve.values)):
                entry = steps.setdefault(f"step_{k}", {"step_count": int(step)})
                returns = episodes.at(step) if episodes is not None else None
                entry[metric] = [float(x) for x in returns] if returns is not None else [float(value)]
        if run.absolute:
            steps["absolute_metrics"] = {m: np.asarray(v).tolist() for m, v in run.absolute.items()}
        if steps:
            seed = f"seed_{run.seed}"
            data.setdefault(run.env or "env", {}).setdefault(run.task, {}).setdefault(run.algorithm, {})[seed] = steps
    return _atomic_write(Path(path), json.dumps(data, indent=1))


def mark_report_folder(folder: str | os.PathLike[str]) -> Path:
    """Write the :data:`REPORT_MARKER` file that tells :func:`~troupe_metrics.load_runs` a folder is a report."""
    return _atomic_write(Path(folder) / REPORT_MARKER, "written by troupe-metrics report; its CSVs are not logs\n")

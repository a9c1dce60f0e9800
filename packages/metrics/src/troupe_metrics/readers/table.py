"""Plain CSV, long or wide.

Long: one row per point, columns ``algorithm, task, seed, step, metric,
value``.  Wide: ``algorithm, task, seed, step`` and one column per metric.
Optional columns: ``config`` (a configuration label) and ``env``.  Column
names are case-insensitive; ``timestep``, ``t_env`` and ``total_timesteps``
are accepted for ``step``.  Empty cells are "not logged".
"""

from __future__ import annotations

import csv
from pathlib import Path

from troupe_metrics.readers.common import add_curve
from troupe_metrics.readers.errors import LogFormatError
from troupe_metrics.runs import Curve, Run

REQUIRED = ("algorithm", "task", "seed", "step")
STEP_ALIASES = ("step", "timestep", "timesteps", "t_env", "total_timesteps", "env_steps")
OPTIONAL = ("config", "env")


def read_table(path: Path) -> list[Run]:
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise LogFormatError(path, "is empty") from None
        names = [h.strip().lower() for h in header]
        col, step_col = _columns(path, names)
        long = "metric" in names or "value" in names
        if long and not ("metric" in names and "value" in names):
            has, lacks = ("metric", "value") if "metric" in names else ("value", "metric")
            raise LogFormatError(
                path,
                f"has a {has!r} column but no {lacks!r} column; a long CSV needs both (one row per point: "
                f"algorithm, task, seed, step, metric, value), a wide one neither (a column per metric)",
            )
        metric_cols = [] if long else [i for i, n in enumerate(names) if i not in col.values()]
        if not long and not metric_cols:
            raise LogFormatError(
                path, "has no metric column: give 'metric' and 'value' (long) or one column per metric (wide)"
            )
        points: dict[tuple, dict[str, tuple[list[float], list[float]]]] = {}
        meta: dict[tuple, dict[str, str]] = {}
        for line, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(names):
                raise LogFormatError(path, f"line {line} has {len(row)} cells, the header has {len(names)}")
            key = (
                row[col["algorithm"]],
                row[col["task"]],
                row[col["seed"]],
                row[col["config"]] if "config" in col else "",
            )
            meta.setdefault(key, {"env": row[col["env"]] if "env" in col else ""})
            step = _number(row[col["step"]], path, line, names[step_col])
            series = points.setdefault(key, {})
            if long:
                value_text = row[names.index("value")]
                if value_text.strip():
                    s, v = series.setdefault(row[names.index("metric")], ([], []))
                    s.append(step)
                    v.append(_number(value_text, path, line, "value"))
            else:
                for i in metric_cols:
                    if row[i].strip():
                        s, v = series.setdefault(header[i].strip(), ([], []))
                        s.append(step)
                        v.append(_number(row[i], path, line, header[i].strip()))
    if not points:
        raise LogFormatError(path, "holds no data rows")
    runs = []
    for (algo, task, seed, config), series in points.items():
        curves: dict[str, Curve] = {}
        for metric, (s, v) in series.items():
            add_curve(curves, metric, s, v, source=path)
        seed_value: int | str = int(seed) if seed.strip().lstrip("-").isdigit() else seed
        runs.append(
            Run(
                algo,
                task,
                seed_value,
                curves,
                config={"config": config} if config else {},
                env=meta[(algo, task, seed, config)]["env"],
                source=str(path),
            )
        )
    return runs


def _number(text: str, path: Path, line: int, column: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise LogFormatError(path, f"line {line}, column {column!r}: {text!r} is not a number") from None


def _columns(path: Path, names: list[str]) -> tuple[dict[str, int], int]:
    """Positions of the key columns (``algorithm``, ``task``, ``seed``, ``step`` and the optional ones)."""
    step_col = next((names.index(a) for a in STEP_ALIASES if a in names), None)
    missing = [c for c in ("algorithm", "task", "seed") if c not in names]
    if step_col is None:
        missing.append("step")
    if missing:
        raise LogFormatError(path, f"misses the column(s) {missing}; a CSV of runs needs {list(REQUIRED)}")
    col = {c: names.index(c) for c in ("algorithm", "task", "seed")}
    col["step"] = step_col
    for c in OPTIONAL:
        if c in names:
            col[c] = names.index(c)
    return col, step_col

"""Stable-Baselines3 run folders: Monitor CSV, logger progress CSV/JSON, EvalCallback npz.

SB3 files do not name the algorithm, so it comes from the ``algorithm``
argument or the run folder's parent name; the task from the argument or the
Monitor header's ``env_id``; the seed from ``seed_<n>`` in the path.
Curves: ``return`` from ``evaluations.npz`` (with the per-episode returns) or
``eval/mean_reward``; ``train_return`` from the Monitor episodes (steps are
the cumulative episode lengths) or ``rollout/ep_rew_mean``; every other
logger key under its own name, at ``time/total_timesteps``.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from troupe_metrics.readers.common import add_curve, plain_number
from troupe_metrics.readers.errors import LogFormatError
from troupe_metrics.runs import Curve, EpisodeReturns

STEP_KEY = "time/total_timesteps"


def read_monitor(path: Path) -> tuple[dict[str, Curve], dict]:
    """``(curves, header)`` of a ``*monitor.csv`` file."""
    with open(path, newline="") as fh:
        first = fh.readline()
        if not first.startswith("#"):
            raise LogFormatError(path, "is not an SB3 Monitor file: the first line must be a '#{...}' JSON header")
        try:
            header = json.loads(first[1:])
        except json.JSONDecodeError:
            raise LogFormatError(path, "has a malformed '#{...}' header line") from None
        reader = csv.DictReader(fh)
        missing = [c for c in ("r", "l") if c not in (reader.fieldnames or [])]
        if missing:
            raise LogFormatError(path, f"misses the column(s) {missing}; a Monitor file has columns r, l, t")
        returns, lengths = [], []
        for line, row in enumerate(reader, start=3):
            try:
                returns.append(float(row["r"]))
                lengths.append(float(row["l"]))
            except (TypeError, ValueError):
                raise LogFormatError(
                    path, f"line {line}: r={row.get('r')!r}, l={row.get('l')!r} are not numbers"
                ) from None
    curves: dict[str, Curve] = {}
    if returns:
        add_curve(curves, "train_return", np.cumsum(lengths), returns)
    return curves, header


def read_progress_csv(path: Path) -> dict[str, Curve]:
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        columns = reader.fieldnames or []
        if STEP_KEY not in columns:
            raise LogFormatError(path, f"has no {STEP_KEY!r} column; is it an SB3 progress.csv?")
        series: dict[str, tuple[list[float], list[float]]] = {c: ([], []) for c in columns if c != STEP_KEY}
        for line, row in enumerate(reader, start=2):
            if None in row:
                raise LogFormatError(path, f"line {line} has more cells than the header")
            step = _cell(row[STEP_KEY], path, line, STEP_KEY)
            for column, (steps, values) in series.items():
                value = _cell(row.get(column) or "", path, line, column)
                if not math.isnan(value):
                    steps.append(step)
                    values.append(value)
    return _curves(series)


def read_progress_json(path: Path) -> dict[str, Curve]:
    series: dict[str, tuple[list[float], list[float]]] = {}
    with open(path) as fh:
        for line, text in enumerate(fh, start=1):
            if not text.strip():
                continue
            try:
                record = json.loads(text)
            except json.JSONDecodeError:
                raise LogFormatError(path, f"line {line} is not a JSON object (truncated file?)") from None
            if STEP_KEY not in record:
                raise LogFormatError(path, f"line {line} has no {STEP_KEY!r}")
            step = plain_number(record[STEP_KEY], path, STEP_KEY)
            for key, value in record.items():
                if key != STEP_KEY and isinstance(value, (int, float)) and not isinstance(value, bool):
                    steps, values = series.setdefault(key, ([], []))
                    steps.append(step)
                    values.append(float(value))
    return _curves(series)


def read_evaluations(path: Path) -> tuple[dict[str, Curve], dict[str, EpisodeReturns]]:
    try:
        with np.load(path, allow_pickle=False) as data:
            timesteps, results = data["timesteps"], data["results"]
            win_rates = data["win_rates"] if "win_rates" in data else None  # troupe-baselines adds these
    except KeyError as err:
        raise LogFormatError(
            path, f"has no {err.args[0]!r} array; SB3's EvalCallback writes timesteps and results"
        ) from None
    except (OSError, ValueError) as err:
        raise LogFormatError(path, f"is not a readable .npz file ({err})") from None
    results = np.asarray(results, dtype=np.float64)
    if results.ndim != 2 or results.shape[0] != timesteps.shape[0]:
        raise LogFormatError(path, f"results must be (evaluations, episodes), got {results.shape}")
    curves: dict[str, Curve] = {}
    add_curve(curves, "return", timesteps, results.mean(axis=1))
    if win_rates is not None and win_rates.shape == timesteps.shape:
        add_curve(curves, "win_rate", timesteps, win_rates)
    episodes = {"return": EpisodeReturns(timesteps, tuple(results))}
    return curves, episodes


def _cell(text: str, path: Path, line: int, column: str) -> float:
    if text == "":
        return float("nan")
    try:
        return float(text)
    except ValueError:
        raise LogFormatError(path, f"line {line}, column {column!r}: {text!r} is not a number") from None


def _curves(series: dict[str, tuple[list[float], list[float]]]) -> dict[str, Curve]:
    curves: dict[str, Curve] = {}
    for key, (steps, values) in series.items():
        add_curve(curves, key, steps, values)
    return curves

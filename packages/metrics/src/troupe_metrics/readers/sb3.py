"""Stable-Baselines3 run folders: Monitor CSV, logger progress CSV/JSON, EvalCallback npz.

SB3 files do not name the algorithm, except that its TensorBoard output goes
to a folder named after the algorithm class (``PPO_1``); otherwise the run
folder's parent name stands in, and the run lists it in ``Run.guessed``.  The
task comes from the Monitor header's ``env_id`` (else the parent name, also
listed), the seed from ``seed_<n>`` in the path; ``load_runs(algorithm=...,
task=...)`` sets them.
Curves: ``return`` from ``evaluations.npz`` (with the per-episode returns) or
``eval/mean_reward``; ``train_return`` from the Monitor episodes (steps are
the cumulative episode lengths) or ``rollout/ep_rew_mean``; every other
logger key under its own name, at ``time/total_timesteps``.
"""

from __future__ import annotations

import csv
import json
import math
import re
import zipfile
from pathlib import Path

import numpy as np

from troupe_metrics.readers.common import add_curve, plain_number
from troupe_metrics.readers.errors import LogFormatError
from troupe_metrics.runs import Curve, EpisodeReturns

STEP_KEY = "time/total_timesteps"
# SB3 names a TensorBoard run folder ``<algorithm class>_<n>`` (``tb_log_name`` defaults to the class name)
SB3_ALGORITHMS = (
    "A2C",
    "ARS",
    "CrossQ",
    "DDPG",
    "DQN",
    "MaskablePPO",
    "PPO",
    "QRDQN",
    "RecurrentPPO",
    "SAC",
    "TD3",
    "TQC",
    "TRPO",
)
_TB_FOLDER = re.compile(rf"({'|'.join(SB3_ALGORITHMS)})_\d+")


def algorithm_from_folder(folder: Path) -> str | None:
    """The algorithm SB3 named a TensorBoard run folder after (``PPO_3`` -> ``ppo``), or None."""
    match = _TB_FOLDER.fullmatch(folder.name)
    return match.group(1).lower() if match else None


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
    """``return`` (and ``ep_length``, and troupe-baselines' ``win_rate``) from an EvalCallback's npz.

    ``results`` and ``ep_lengths`` are ``(evaluations, episodes)``; their
    per-episode values are kept as :class:`EpisodeReturns`.
    """
    if not zipfile.is_zipfile(path):
        raise LogFormatError(
            path, "is not an .npz archive (SB3's EvalCallback writes one with timesteps, results and ep_lengths)"
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            held = sorted(data.files)
            arrays = {key: data[key] for key in ("timesteps", "results", "ep_lengths", "win_rates") if key in held}
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise LogFormatError(path, f"is a damaged .npz archive ({err})") from None
    missing = [key for key in ("timesteps", "results") if key not in arrays]
    if missing:
        raise LogFormatError(
            path,
            f"has no {' and no '.join(repr(k) for k in missing)} array (it holds {held}); "
            "SB3's EvalCallback writes timesteps, results and ep_lengths",
        )
    timesteps = _numbers(arrays["timesteps"], path, "timesteps").reshape(-1)
    curves: dict[str, Curve] = {}
    episodes: dict[str, EpisodeReturns] = {}
    for key, name in (("results", "return"), ("ep_lengths", "ep_length")):
        if key not in arrays:
            continue
        per_episode = _numbers(arrays[key], path, key)
        if per_episode.ndim == 1:
            per_episode = per_episode[:, None]
        if per_episode.ndim != 2 or per_episode.shape[0] != timesteps.size:
            raise LogFormatError(
                path,
                f"timesteps has {timesteps.size} entries but {key} has shape {arrays[key].shape}; "
                f"{key} needs one row per evaluation (evaluations x episodes)",
            )
        add_curve(curves, name, timesteps, per_episode.mean(axis=1), source=path)
        episodes[name] = EpisodeReturns(timesteps, tuple(per_episode))
    win_rates = arrays.get("win_rates")  # troupe-baselines adds these
    if win_rates is not None and win_rates.shape == timesteps.shape:
        add_curve(curves, "win_rate", timesteps, _numbers(win_rates, path, "win_rates"), source=path)
    return curves, episodes


def _numbers(array: np.ndarray, path: Path, key: str) -> np.ndarray:
    try:
        return np.asarray(array, dtype=np.float64)
    except (TypeError, ValueError):
        raise LogFormatError(path, f"the {key!r} array holds {array.dtype} values, not numbers") from None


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

"""Helpers shared by the readers."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from troupe_metrics.readers.errors import DroppedInputWarning, LogFormatError
from troupe_metrics.runs import Curve

# native key -> canonical curve name
CANONICAL = {
    "test_return_mean": "return",
    "test_battle_won_mean": "win_rate",
    "return_mean": "train_return",
    "eval/mean_reward": "return",
    "rollout/ep_rew_mean": "train_return",
    "metrics/averagereturn": "return",
    "averagereturn/metrics/averagereturn": "return",
    "eval/return": "return",
    "eval/win_rate": "win_rate",
}


def read_json(path: Path) -> Any:
    try:
        text = path.read_text()
    except OSError as err:
        raise LogFormatError(path, f"cannot be read ({err.strerror})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        if not text.strip():
            raise LogFormatError(path, "is empty; a JSON file was expected") from None
        # cut off mid-write: the parser ran into the end of the text (or of an unterminated string)
        truncated = err.pos >= len(text.rstrip()) or err.msg.startswith("Unterminated string")
        hint = "; the file looks truncated (a run still writing it, or a full disk?)" if truncated else ""
        raise LogFormatError(
            path, f"is not valid JSON ({err.msg} at line {err.lineno} column {err.colno}{hint})"
        ) from None


def plain_number(value: Any, path: Path, what: str) -> float:
    """A JSON value as a float; sacred's jsonpickle objects (``{"py/object": ..., "value": x}``) too."""
    if isinstance(value, dict):
        if "value" in value:
            return plain_number(value["value"], path, what)
        if "py/reduce" in value or "py/object" in value:
            raise LogFormatError(path, f"{what}: a pickled object {value!r} is not a number")
    if value is None:
        return float("nan")
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise LogFormatError(path, f"{what}: {value!r} is not a number")
    try:
        return float(value)
    except ValueError:
        raise LogFormatError(path, f"{what}: {value!r} is not a number") from None


def add_curve(curves: dict[str, Curve], name: str, steps, values, source: Path | None = None) -> None:
    """Add a curve under its native name and, if it has one, its canonical name; NaN points are dropped.

    A canonical curve (return, win rate, training return) logged only as null
    values is left out with a :class:`DroppedInputWarning` naming ``source``.
    """
    steps = np.asarray(steps, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    keep = ~(np.isnan(steps) | np.isnan(values))
    if not keep.any():
        canonical = CANONICAL.get(name.lower(), name if name in CANONICAL.values() else None)
        if steps.size and canonical and source is not None:
            warnings.warn(
                f"{source}: {name!r} holds {steps.size} entries and not one number (all null or NaN), so this run "
                f"has no {canonical!r} curve from it; did the evaluation fail?",
                DroppedInputWarning,
                stacklevel=2,
            )
        return
    curve = Curve.from_log(steps[keep], values[keep])
    curves[name] = curve
    canonical = CANONICAL.get(name.lower())
    if canonical and canonical not in curves:
        curves[canonical] = curve


def seed_from_path(path: Path) -> int | str:
    """``seed_3``, ``seed3``, ``run_3`` or ``3`` in the folder names -> 3; else the folder name."""
    for part in reversed(path.parts):
        match = re.fullmatch(r"(?:seed|run|s)?[_-]?(\d+)", part)
        if match:
            return int(match.group(1))
    return path.name

"""marl-eval JSON: ``{env: {task: {algorithm: {seed: {step_k: {metric: [values], ...}}}}}}``.

Every metric at a step is a list (one value per evaluation episode, or one
aggregate value); the curve holds its mean and the run keeps the lists as
per-episode returns.  ``step_count`` gives the step (else the index of the
``step_<k>`` key); ``absolute_metrics`` go to ``Run.absolute``.  Keys are
lower-cased, as marl-eval does.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from troupe_metrics.readers.common import add_curve, plain_number, read_json
from troupe_metrics.readers.errors import LogFormatError
from troupe_metrics.runs import Curve, EpisodeReturns, Run

IGNORED = {"step_count", "elapsed_time", "steps_per_second"}


def looks_like_marl_eval(data: Any) -> bool:
    try:
        env = next(iter(data.values()))
        task = next(iter(env.values()))
        algo = next(iter(task.values()))
        seed = next(iter(algo.values()))
        return isinstance(seed, dict) and any(re.match(r"step_\d+|absolute_metrics", str(k).lower()) for k in seed)
    except (AttributeError, StopIteration, TypeError):
        return False


def read_marl_eval(path: Path) -> list[Run]:
    data = read_json(path)
    if not looks_like_marl_eval(data):
        raise LogFormatError(
            path, "is not marl-eval JSON (env -> task -> algorithm -> seed -> step_<k> -> metric lists)"
        )
    runs = []
    for env, tasks in data.items():
        for task, algos in tasks.items():
            for algo, seeds in algos.items():
                for seed, steps in seeds.items():
                    runs.append(_run(path, env.lower(), task.lower(), algo.lower(), seed, steps))
    if not runs:
        raise LogFormatError(path, "holds no runs")
    return runs


def _run(path: Path, env: str, task: str, algo: str, seed: str, steps: dict) -> Run:
    where = f"{env}/{task}/{algo}/{seed}"
    series: dict[str, tuple[list[float], list[np.ndarray]]] = {}
    absolute: dict[str, np.ndarray] = {}
    keyed = []
    for key, record in steps.items():
        key = str(key).lower()
        if key == "absolute_metrics":
            absolute = {
                m.lower(): _values(v, path, f"{where}/{key}/{m}") for m, v in record.items() if m.lower() not in IGNORED
            }
            continue
        match = re.fullmatch(r"step_(\d+)", key)
        if not match or not isinstance(record, dict):
            raise LogFormatError(path, f"{where}: key {key!r} is neither 'step_<k>' nor 'absolute_metrics'")
        keyed.append((int(match.group(1)), record))
    for index, record in sorted(keyed):
        record = {str(k).lower(): v for k, v in record.items()}
        step = (
            plain_number(record["step_count"], path, f"{where} step_count") if "step_count" in record else float(index)
        )
        for metric, value in record.items():
            if metric in IGNORED:
                continue
            values = _values(value, path, f"{where}/step_{index}/{metric}")
            s, v = series.setdefault(metric, ([], []))
            s.append(step)
            v.append(values)
    curves: dict[str, Curve] = {}
    episodes: dict[str, EpisodeReturns] = {}
    for metric, (s, v) in series.items():
        add_curve(curves, metric, s, [x.mean() if x.size else np.nan for x in v], source=Path(f"{path}: {where}"))
        episodes[metric] = EpisodeReturns(np.array(s), tuple(v))
    if not curves and not absolute:
        raise LogFormatError(path, f"{where} is an empty run")
    seed_value: int | str = int(seed) if str(seed).isdigit() else str(seed).lower()
    if isinstance(seed_value, str) and re.fullmatch(r"seed_\d+", seed_value):
        seed_value = int(seed_value[5:])
    return Run(algo, task, seed_value, curves, episodes=episodes, absolute=absolute, env=env, source=str(path))


def _values(value: Any, path: Path, what: str) -> np.ndarray:
    if isinstance(value, list):
        return np.array([plain_number(x, path, what) for x in value], dtype=np.float64)
    return np.array([plain_number(value, path, what)], dtype=np.float64)

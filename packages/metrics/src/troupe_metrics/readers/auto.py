"""``load_runs``: find and read the runs under one or more paths."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path

from troupe_metrics.readers import marl_eval, sacred, sb3, table, tensorboard
from troupe_metrics.readers.common import add_curve, read_json, seed_from_path
from troupe_metrics.readers.errors import DroppedInputWarning, DuplicateRunWarning, LogFormatError
from troupe_metrics.runs import Curve, EpisodeReturns, Run, RunSet
from troupe_metrics.writers import REPORT_MARKER

FORMATS = ("auto", "sacred", "sb3", "tensorboard", "marl-eval", "csv")
_SB3_NAMES = ("progress.csv", "progress.json", "evaluations.npz")  # also troupe-baselines run folders


def _is_events(path: Path) -> bool:
    return path.name.startswith("events.out.tfevents")


def _is_monitor(path: Path) -> bool:
    return path.name.endswith("monitor.csv")


def _is_sb3_file(path: Path) -> bool:
    return path.name in _SB3_NAMES or _is_monitor(path) or _is_events(path)


def load_runs(
    paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    format: str = "auto",
    *,
    algorithm: str | Mapping[str, str] | None = None,
    task: str | Mapping[str, str] | None = None,
    seed: int | str | None = None,
    exclude: Iterable[str | os.PathLike[str]] = (),
) -> RunSet:
    """Every run found under ``paths`` (files or folders, searched recursively).

    ``format`` names the reader (see :mod:`troupe_metrics.readers`) or
    ``"auto"`` to detect it per file.  ``algorithm``, ``task`` and ``seed``
    fill in what a format does not record (SB3 and TensorBoard logs) and
    override it otherwise.  ``algorithm`` and ``task`` may also map folder
    names to names (``{"a2c_eval": "a2c"}``): every run under a folder of that
    name gets it.  What a reader had to guess (an SB3 algorithm from a folder
    name) is listed in ``run.guessed``.

    Logs that are left out, such as an EPyMARL run folder without its
    ``config.json`` or a return curve of nulls only, give a
    :class:`DroppedInputWarning` naming the path.

    The search leaves out the folders in ``exclude`` and every folder holding
    :data:`~troupe_metrics.writers.REPORT_MARKER` (a ``troupe-metrics report``
    output).  Runs with the same algorithm, task, seed and configuration (a
    copied or resumed run folder) are read once: the one logged to the latest
    step is kept, and a :class:`DuplicateRunWarning` names both paths.
    """
    if format not in FORMATS:
        raise ValueError(f"unknown format {format!r}; formats are {FORMATS}")
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    skip = frozenset(Path(p).resolve() for p in exclude)
    runs: list[Run] = []
    for raw in paths:
        path = Path(raw)
        if not path.exists():
            raise LogFormatError(path, "does not exist; check the path")
        if _is_report(path):
            raise LogFormatError(
                path, f"is a troupe-metrics report (it holds {REPORT_MARKER}), not logs; give its runs.csv to read it"
            )
        found = _load(path, format, skip)
        if not found:
            known = f"logs in a known format ({', '.join(FORMATS[1:])})" if format == "auto" else f"{format} logs"
            other = "" if format == "auto" else ", or another format"
            raise LogFormatError(path, f"holds no {known}; give the folder your tool wrote its runs to{other}")
        runs.extend(found)
    _rename(runs, "algorithm", algorithm)
    _rename(runs, "task", task)
    for run in runs:
        if seed is not None:
            run.seed = seed
    return RunSet(_drop_duplicates(runs))


def _rename(runs: list[Run], key: str, name: str | Mapping[str, str] | None) -> None:
    """Set ``key`` of every run to ``name``, or of the runs under each folder named in a mapping."""
    if name is None:
        return
    mapping = name if isinstance(name, Mapping) else None
    used = set()
    for run in runs:
        if mapping is None:
            value = name
        else:
            folders = set(Path(run.source).parts)
            hits = [folder for folder in mapping if folder in folders]
            if not hits:
                continue
            used.update(hits)
            value = mapping[hits[-1]]
        setattr(run, key, str(value))
        run.guessed = tuple(g for g in run.guessed if not g.startswith(key))
        if key == "task":
            run.env = ""
            run.__post_init__()
    unused = sorted(set(mapping or ()) - used)
    if unused:
        raise ValueError(
            f"no run lies in a folder named {', '.join(map(repr, unused))} (given as --{key} FOLDER=NAME); "
            "name a folder on the runs' paths"
        )


def _is_report(path: Path) -> bool:
    return (path / REPORT_MARKER).is_file()


def _drop_duplicates(runs: list[Run]) -> list[Run]:
    """One run per (algorithm, task, seed, configuration): the one logged to the latest step, else the first found."""
    kept: dict[tuple, Run] = {}
    for run in runs:
        first = kept.setdefault(_identity(run), run)
        if first is run:
            continue
        keep, drop = (run, first) if _last_step(run) > _last_step(first) else (first, run)
        kept[_identity(run)] = keep
        warnings.warn(
            f"{first.source} and {run.source} are the same run ({run.algorithm} on {run.task}, seed {run.seed!r}, "
            f"same configuration; a copy or a resumed folder?): using {keep.source} (logged to step "
            f"{_last_step(keep):g}) and leaving out {drop.source}; move the copy away to silence this",
            DuplicateRunWarning,
            stacklevel=3,
        )
    return [run for run in runs if kept[_identity(run)] is run]


def _identity(run: Run) -> tuple:
    return (run.algorithm, run.task, run.seed, run.config_id)


def _last_step(run: Run) -> float:
    return max((float(c.steps[-1]) for c in run.curves.values() if len(c)), default=float("-inf"))


def _load(path: Path, fmt: str, skip: frozenset[Path]) -> list[Run]:
    if path.is_file():
        return _load_file(path, fmt)
    if fmt in ("auto", "sacred") and sacred.is_sacred_run(path):
        return [sacred.read_sacred_run(path)]
    runs: list[Run] = []
    files = sorted(p for p in path.iterdir() if p.is_file())
    if fmt in ("auto", "sacred") and sacred.lacks_config(path):
        warnings.warn(
            f"{path}: an EPyMARL (sacred) run folder without config.json, which names its algorithm, task and "
            "seed: the run is left out; copy its config.json back beside metrics.json",
            DroppedInputWarning,
            stacklevel=3,
        )
        files = [p for p in files if p.name not in sacred.RUN_FILES]
    if fmt in ("auto", "sb3", "tensorboard"):
        wanted = [p for p in files if (_is_events(p) if fmt == "tensorboard" else _is_sb3_file(p))]
        if wanted:
            runs.append(_read_run_folder(path, wanted))
    if fmt in ("auto", "marl-eval", "csv"):
        for p in files:
            if _is_sb3_file(p):
                continue
            if p.suffix == ".json" and fmt in ("auto", "marl-eval"):
                data = read_json(p)
                if marl_eval.looks_like_marl_eval(data):
                    runs.extend(marl_eval.read_marl_eval(p))
                elif fmt == "marl-eval":
                    raise LogFormatError(p, "is not marl-eval JSON")
            elif p.suffix == ".csv" and fmt in ("auto", "csv"):
                runs.extend(table.read_table(p))
    for sub in sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith((".", "_"))):
        if not _is_report(sub) and sub.resolve() not in skip:
            runs.extend(_load(sub, fmt, skip))
    return runs


def _load_file(path: Path, fmt: str) -> list[Run]:
    if path.name in ("metrics.json", "config.json", "info.json", "run.json") and fmt in ("auto", "sacred"):
        return [sacred.read_sacred_run(path.parent)]
    if fmt in ("auto", "sb3", "tensorboard") and _is_sb3_file(path):
        return [_read_run_folder(path.parent, [path])]
    if fmt in ("auto", "marl-eval") and path.suffix == ".json":
        return marl_eval.read_marl_eval(path)
    if fmt in ("auto", "csv") and path.suffix == ".csv":
        return table.read_table(path)
    raise LogFormatError(path, f"is not a file the {fmt!r} reader knows")


def _read_run_folder(folder: Path, files: list[Path]) -> Run:
    """One SB3 / TensorBoard run from the files of its folder."""
    curves: dict[str, Curve] = {}
    episodes: dict[str, EpisodeReturns] = {}
    task = None
    # the evaluation data first, so that it provides the canonical "return" curve
    for path in sorted(files, key=lambda p: (p.name != "evaluations.npz", _is_events(p), p.name)):
        if path.name == "evaluations.npz":
            found, episodes = sb3.read_evaluations(path)
        elif path.name == "progress.csv":
            found = sb3.read_progress_csv(path)
        elif path.name == "progress.json":
            found = sb3.read_progress_json(path)
        elif _is_monitor(path):
            found, header = sb3.read_monitor(path)
            task = task or header.get("env_id")
        else:
            found = {}
            for tag, (steps, values) in tensorboard.read_events(path).items():
                add_curve(found, tag, steps, values)
        for name, curve in found.items():
            curves.setdefault(name, curve)
    if not curves:
        raise LogFormatError(folder, f"is an empty run: {', '.join(p.name for p in files)} hold no data")
    ours = _troupe_run_info(folder)
    if ours is not None:  # a troupe-baselines run folder names what it trained
        return Run(
            algorithm=str(ours["algorithm"]),
            task=str(ours["task"]),
            seed=ours.get("seed", seed_from_path(folder)),
            curves=curves,
            episodes=episodes,
            config=dict(ours.get("hyperparameters", {})),
            source=str(folder),
        )
    # SB3 records no algorithm; its TensorBoard folders (PPO_1) name one, else the folder name is a guess
    algorithm = sb3.algorithm_from_folder(folder)
    guessed = []
    if algorithm is None:
        algorithm = folder.parent.name or "unknown"
        guessed.append(f"algorithm {algorithm!r} (the name of the folder above {folder.name})")
    if task is None:
        task = folder.parent.name or "unknown"
        guessed.append(f"task {task!r} (the name of the folder above {folder.name}; no Monitor file names an env_id)")
    return Run(
        algorithm=algorithm,
        task=task,
        seed=seed_from_path(folder),
        curves=curves,
        episodes=episodes,
        source=str(folder),
        guessed=tuple(guessed),
    )


def _troupe_run_info(folder: Path) -> dict | None:
    """``run.json`` of a troupe-baselines run folder, or None for other folders."""
    path = folder / "run.json"
    if not path.is_file():
        return None
    info = read_json(path)
    if not isinstance(info, dict) or "troupe_baselines_version" not in info:
        return None
    for key in ("algorithm", "task"):
        if key not in info:
            raise LogFormatError(path, f"names no {key!r}; is it a troupe-baselines run.json?")
    return info

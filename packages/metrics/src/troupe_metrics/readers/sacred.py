"""EPyMARL / pymarl run folders written by sacred's FileStorageObserver.

``<run>/config.json`` gives the algorithm (``name``), the task
(``env_args.key``, or ``env_args.map_name`` for SMAC) and the seed;
``metrics.json`` (or, without it, ``info.json``) the curves, keyed as
EPyMARL logs them (``test_return_mean`` becomes ``return`` too,
``test_battle_won_mean`` ``win_rate``).  The step is EPyMARL's ``t_env``.
"""

from __future__ import annotations

from pathlib import Path

from troupe_metrics.readers.common import add_curve, plain_number, read_json
from troupe_metrics.readers.errors import LogFormatError
from troupe_metrics.runs import Curve, Run

# the files sacred's FileStorageObserver writes into a run folder
RUN_FILES = ("config.json", "metrics.json", "info.json", "run.json", "cout.txt")


def is_sacred_run(folder: Path) -> bool:
    return (folder / "config.json").is_file() and (
        (folder / "metrics.json").is_file() or (folder / "info.json").is_file()
    )


def lacks_config(folder: Path) -> bool:
    """A sacred run folder (metrics.json or info.json beside sacred's run.json or cout.txt) without config.json."""
    logged = (folder / "metrics.json").is_file() or (folder / "info.json").is_file()
    sacred_files = (folder / "run.json").is_file() or (folder / "cout.txt").is_file()
    return logged and sacred_files and not (folder / "config.json").is_file() and not _troupe_run(folder)


def _troupe_run(folder: Path) -> bool:
    """troupe-baselines run folders hold a run.json too (with its version), beside SB3-style files."""
    return (folder / "evaluations.npz").is_file() or (folder / "progress.csv").is_file()


def read_sacred_run(folder: Path) -> Run:
    folder = Path(folder)
    config_path = folder / "config.json"
    if not config_path.is_file():
        raise LogFormatError(folder, "is not a sacred run folder: config.json is missing")
    config = read_json(config_path)
    if not isinstance(config, dict):
        raise LogFormatError(config_path, "must hold a JSON object")
    env_args = config.get("env_args") or {}
    task = env_args.get("key") or env_args.get("map_name") or config.get("env")
    algorithm = config.get("name")
    if not algorithm or not task:
        raise LogFormatError(config_path, "names no algorithm ('name') or task ('env_args.key' / 'env_args.map_name')")
    curves: dict[str, Curve] = {}
    metrics_path = folder / "metrics.json"
    if metrics_path.is_file():
        metrics = read_json(metrics_path)
        if not isinstance(metrics, dict):
            raise LogFormatError(metrics_path, "must map metric names to {steps, values}")
        for key, entry in metrics.items():
            if not isinstance(entry, dict) or "steps" not in entry or "values" not in entry:
                raise LogFormatError(metrics_path, f"metric {key!r} has no 'steps' and 'values' lists")
            if len(entry["steps"]) != len(entry["values"]):
                raise LogFormatError(
                    metrics_path, f"metric {key!r}: {len(entry['steps'])} steps but {len(entry['values'])} values"
                )
            steps = [plain_number(s, metrics_path, f"{key} step") for s in entry["steps"]]
            values = [plain_number(v, metrics_path, key) for v in entry["values"]]
            add_curve(curves, key, steps, values, source=metrics_path)
    else:
        info_path = folder / "info.json"
        info = read_json(info_path)
        for key, values in info.items():
            if key.endswith("_T") or f"{key}_T" not in info:
                continue
            steps = info[f"{key}_T"]
            if len(steps) != len(values):
                raise LogFormatError(info_path, f"{key!r}: {len(steps)} steps but {len(values)} values")
            add_curve(
                curves,
                key,
                [plain_number(s, info_path, key) for s in steps],
                [plain_number(v, info_path, key) for v in values],
                source=info_path,
            )
    if not curves:
        raise LogFormatError(folder, "is an empty run: no metric was logged")
    return Run(
        algorithm=str(algorithm),
        task=str(task),
        seed=config.get("seed", folder.name),
        curves=curves,
        config=config,
        source=str(folder),
    )

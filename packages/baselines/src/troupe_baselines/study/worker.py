"""One work unit of a study, in its folders: a run, or a seed group's runs (``seed_groups``); new, resumed from
the last checkpoint, or skipped if finished.

The same run machinery as ``troupe-train`` (:mod:`troupe_baselines.run_folder`):
a run or a group killed at any moment resumes exactly.  The output goes to
``stdout.txt`` (a group's: in its first run's folder) and SB3's log to
``log.txt`` in each run's folder.  Whatever the unit raises (a diverged run's
non-finite parameters too) comes back as a failed result with its error, for
each of its runs; the driver retries them or records them.
"""

from __future__ import annotations

import contextlib
import shutil
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from troupe_baselines.study.plan import PlannedRun

LOG_FORMATS = ["csv", "log"]


class DivergenceCheck(BaseCallback):
    """Raise ``FloatingPointError`` when a parameter becomes NaN or infinite (checked every ``every`` steps)."""

    def __init__(self, every: int) -> None:
        super().__init__()
        self.every, self._last = max(every, 1), 0

    def _on_step(self) -> bool:
        now = self.model.num_timesteps
        if now // self.every > self._last // self.every:
            for module, state in self.model.get_parameters().items():
                for name, tensor in state.items():
                    if tensor.is_floating_point() and not bool(th.isfinite(tensor).all()):
                        raise FloatingPointError(
                            f"{module}.{name} became NaN or infinite by step {now} (the run diverged)"
                        )
        self._last = now
        return True


def is_finished(folder: Path) -> bool:
    import json

    try:
        return bool(json.loads((folder / "run.json").read_text()).get("finished"))
    except (OSError, ValueError):
        return False


def execute(run: PlannedRun, folder: Path, on_checkpoint: Callable[[Path], None] | None = None) -> dict[str, Any]:
    """Train ``run`` in ``folder`` to its budget; ``{"status": "done" | "failed", ...}`` (never raises)."""
    from troupe_baselines.run_folder import new_run, resumed_run, train

    th.set_num_threads(1)
    folder = Path(folder)
    start = time.perf_counter()
    try:
        if is_finished(folder):
            return {"status": "done", "steps": 0, "seconds": 0.0, "skipped": True}
        if not (folder / "checkpoints" / "last.zip").exists() and folder.exists():
            shutil.rmtree(folder)  # killed before its first checkpoint: nothing to resume, start again
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / "stdout.txt", "a") as out, contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            if (folder / "checkpoints" / "last.zip").exists():
                training = resumed_run(folder, threads=1)
            else:
                training = new_run(run.algorithm, run.task, folder, seed=run.seed, **_settings(run))
            assert training is not None  # not finished (checked above)
            trained = train(training, on_checkpoint=on_checkpoint, callbacks=[DivergenceCheck(run.checkpoint_freq)])
        return {"status": "done", "steps": trained.steps, "seconds": trained.seconds}
    except Exception as err:  # a failed run is recorded, and the study goes on
        return {
            "status": "failed",
            "error": f"{type(err).__name__}: {' '.join(str(err).split())}",
            "traceback": traceback.format_exc(),
            "seconds": time.perf_counter() - start,
        }


def _settings(run: PlannedRun) -> dict[str, Any]:
    """What ``new_run`` and ``new_group`` take of a planned run, besides its algorithm, task and seed."""
    return {
        "timesteps": run.timesteps,
        "eval_freq": run.eval_freq,
        "eval_episodes": run.eval_episodes,
        "checkpoint_freq": run.checkpoint_freq,
        "hyperparameters": run.hyperparameters,
        "log_formats": LOG_FORMATS,
        "keep_models": run.keep_models,
        "extra_info": {
            "study": {"label": run.label, "config": run.config, "stage": run.stage, "set": run.hyperparameters}
        },
    }


def execute_group(
    runs: Sequence[PlannedRun], folders: Sequence[Path], on_checkpoint: Callable[[Path], None] | None = None
) -> list[dict[str, Any]]:
    """Train the seeds ``runs`` (one task, algorithm and config) as one seed group; a result per run (never raises).

    The group resumes from the last checkpoint that all its runs have; without
    one (killed before its first) it starts again.
    """
    from troupe_baselines.common.seed_checkpoints import consistent_checkpoints
    from troupe_baselines.run_folder import new_group, resumed_group, train_group

    th.set_num_threads(1)
    folders = [Path(f) for f in folders]
    start = time.perf_counter()
    try:
        if all(is_finished(f) for f in folders):
            return [{"status": "done", "steps": 0, "seconds": 0.0, "skipped": True} for _ in runs]
        resumable = consistent_checkpoints([f / "checkpoints" for f in folders]) is not None
        for folder in folders:
            if not resumable and folder.exists():
                shutil.rmtree(folder)  # killed before the group's first checkpoint: start again
            folder.mkdir(parents=True, exist_ok=True)
        with (
            open(folders[0] / "stdout.txt", "a") as out,
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(out),
        ):
            if resumable:
                resumed = resumed_group(folders[0], threads=1)
                assert resumed is not None  # not finished (checked above)
                group, trainings = resumed
            else:
                first = runs[0]
                group, trainings = new_group(
                    first.algorithm, first.task, folders, seeds=[r.seed for r in runs], **_settings(first)
                )
            checks = [[DivergenceCheck(runs[0].checkpoint_freq)] for _ in trainings]
            trained = train_group(group, trainings, on_checkpoint=on_checkpoint, callbacks=checks)
        by_folder = {t.folder: result for t, result in zip(trainings, trained)}
        return [{"status": "done", "steps": by_folder[f].steps, "seconds": by_folder[f].seconds} for f in folders]
    except Exception as err:  # the group's runs are recorded failed, and the study goes on
        failed = {
            "status": "failed",
            "error": f"{type(err).__name__}: {' '.join(str(err).split())}",
            "traceback": traceback.format_exc(),
            "seconds": time.perf_counter() - start,
        }
        return [dict(failed) for _ in runs]


def execute_unit(
    unit: Sequence[PlannedRun], folders: Sequence[Path], on_checkpoint: Callable[[Path], None] | None = None
) -> list[dict[str, Any]]:
    """A result per run of ``unit``: one run alone, or several as a seed group."""
    if len(unit) == 1:
        return [execute(unit[0], Path(folders[0]), on_checkpoint)]
    return execute_group(unit, folders, on_checkpoint)


def execute_in_study(unit_json: list[dict[str, Any]], study_dir: str) -> list[dict[str, Any]]:
    """:func:`execute_unit` for a process pool: the unit's runs as JSON, their folders inside ``study_dir``."""
    unit = [PlannedRun.from_json(r) for r in unit_json]
    return execute_unit(unit, [Path(study_dir) / run.run_id for run in unit])

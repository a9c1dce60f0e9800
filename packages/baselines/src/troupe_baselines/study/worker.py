"""One training run of a study, in its folder: new, resumed from its last checkpoint, or skipped if finished.

The same run machinery as ``troupe-train`` (:mod:`troupe_baselines.run_folder`):
a run killed at any moment resumes exactly.  The run's output goes to
``stdout.txt`` and SB3's log to ``log.txt`` in its folder.  Whatever the run
raises (a diverged run's non-finite parameters too) comes back as a failed
result with its error; the driver retries it or records it.
"""

from __future__ import annotations

import contextlib
import shutil
import time
import traceback
from collections.abc import Callable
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
                training = new_run(
                    run.algorithm,
                    run.task,
                    folder,
                    timesteps=run.timesteps,
                    seed=run.seed,
                    eval_freq=run.eval_freq,
                    eval_episodes=run.eval_episodes,
                    checkpoint_freq=run.checkpoint_freq,
                    hyperparameters=run.hyperparameters,
                    log_formats=LOG_FORMATS,
                    keep_models=run.keep_models,
                    extra_info={
                        "study": {
                            "label": run.label,
                            "config": run.config,
                            "stage": run.stage,
                            "set": run.hyperparameters,
                        }
                    },
                )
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


def execute_in_study(run_json: dict[str, Any], study_dir: str) -> dict[str, Any]:
    """:func:`execute` for a process pool: the run as JSON, its folder inside ``study_dir``."""
    run = PlannedRun.from_json(run_json)
    return execute(run, Path(study_dir) / run.run_id)

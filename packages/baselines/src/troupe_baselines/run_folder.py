"""A resumable training run in a folder: what ``troupe-train`` and ``troupe-study``'s workers both run.

A run folder holds ``run.json`` (what is trained, with which hyperparameters,
and whether it finished), ``progress.csv`` (SB3 logger), ``evaluations.npz``,
``best_model.zip``, ``final_model.zip``, ``checkpoints/last.zip`` and, with
``keep_models``, ``models/model_<step>.zip`` at every evaluation.
:func:`new_run` and :func:`resumed_run` check and build a run without writing
anything; :func:`train` trains it to its budget.  A run killed at any moment and
resumed from its last checkpoint writes the same result files as the
uninterrupted run (``tests/test_resume_exact.py``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

import troupe_baselines
from troupe_baselines import ALGORITHMS
from troupe_baselines.cli_input import UsageError, make_env_factory, read_run_info, training_envs
from troupe_baselines.common.base_class import MultiAgentAlgorithm
from troupe_baselines.common.callbacks import CheckpointCallback, EvalCallback
from troupe_baselines.common.io import atomic_write_json
from troupe_baselines.common.logger import configure_logger

DEFAULT_LOG_FORMATS = ["stdout", "csv"]


class TrainingRun(NamedTuple):
    """A checked training run: the model, its env factory, its folder and run.json (nothing is written yet)."""

    model: MultiAgentAlgorithm
    factory: Callable[[], Any]
    folder: Path
    info: dict[str, Any]
    resumed: bool


@dataclasses.dataclass
class Trained:
    """What :func:`train` did: the evaluations, and the steps trained in how many seconds."""

    timesteps: list[int]
    results: list[list[float]]
    steps: int
    seconds: float

    @property
    def steps_per_second(self) -> float:
        return self.steps / max(self.seconds, 1e-9)


def new_run(
    algo: str,
    env: str,
    folder: Path,
    *,
    timesteps: int,
    seed: int,
    eval_freq: int,
    eval_episodes: int,
    checkpoint_freq: int,
    hyperparameters: dict[str, Any],
    log_formats: Sequence[str],
    threads: int = 1,
    keep_models: bool = False,
    extra_info: dict[str, Any] | None = None,
) -> TrainingRun:
    """A new run of ``algo`` on ``env`` (a troupe_envs id or ``module:callable``) in ``folder``, checked and built."""
    cls = ALGORITHMS[algo]
    n_envs = cls.config_class(**hyperparameters).n_envs  # checks the values before any env is made
    factory = make_env_factory(env)
    model = cls(training_envs(env, n_envs), seed=seed, n_threads=threads, **hyperparameters)
    info = {
        "troupe_baselines_version": troupe_baselines.__version__,
        "algorithm": cls.name,
        "env": env,
        "task": env,
        "seed": seed,
        "timesteps": timesteps,
        "eval_freq": eval_freq,
        "eval_episodes": eval_episodes,
        "checkpoint_freq": checkpoint_freq,
        "log_formats": list(log_formats),
        "hyperparameters": dataclasses.asdict(model.config),
        **({"keep_models": True} if keep_models else {}),
        **(extra_info or {}),
    }
    return TrainingRun(model, factory, Path(folder), info, resumed=False)


def resumed_run(
    folder: Path,
    *,
    timesteps: int | None = None,
    log_formats: Sequence[str] | None = None,
    threads: int = 1,
    notes: list[str] | None = None,
) -> TrainingRun | None:
    """The run in ``folder`` from its last checkpoint; ``None`` if it finished and no more is asked.

    ``timesteps`` sets a new budget and ``log_formats`` replaces the run's; what
    they change is said in ``notes``.
    """
    info = read_run_info(folder)
    notes = [] if notes is None else notes
    stored = info.get("log_formats", DEFAULT_LOG_FORMATS)
    formats = list(stored if log_formats is None else log_formats)
    if formats != stored:
        notes.append(f"logging to {','.join(formats)} (the run logged to {','.join(stored)})")
    budget = info["timesteps"] if timesteps is None else timesteps
    if info.get("finished") and budget <= info["num_timesteps"]:
        return None
    checkpoint = folder / "checkpoints" / "last.zip"
    if not checkpoint.exists():
        raise UsageError(f"{checkpoint} is missing; nothing to resume (start a new run without --resume)")
    factory = make_env_factory(info["env"])
    envs = training_envs(info["env"], info["hyperparameters"]["n_envs"])
    model = ALGORITHMS[info["algorithm"]].load_checkpoint(checkpoint, env=envs, n_threads=threads)
    if timesteps is not None and timesteps <= model.num_timesteps:
        raise UsageError(
            f"--timesteps {timesteps} is not above the {model.num_timesteps} steps that {folder} has "
            "trained; give more to train further"
        )
    if budget != info["timesteps"]:
        notes.append(f"training {folder} to {budget} steps (its budget was {info['timesteps']})")
    info = {**info, "timesteps": budget, "log_formats": formats, "finished": False}
    return TrainingRun(model, factory, folder, info, resumed=True)


def train(
    run: TrainingRun,
    *,
    progress_bar: bool = False,
    on_checkpoint: Callable[[Path], None] | None = None,
    callbacks: Sequence[BaseCallback] = (),
) -> Trained:
    """Train ``run`` to its budget, writing its folder; evaluates at the last step too, then marks it finished.

    ``on_checkpoint(path)`` is called after every checkpoint is written (a
    study's Ray worker sends the folder to the driver then); ``callbacks`` run
    after the evaluation and checkpoint callbacks at every step.
    """
    model, factory, folder, info, resumed = run
    atomic_write_json(folder / "run.json", info)
    resume_step = model.num_timesteps if resumed else None
    model.set_logger(configure_logger(folder, info["log_formats"], resume_step=resume_step))
    evaluation = EvalCallback(
        factory(),
        info["eval_freq"],
        info["eval_episodes"],
        log_path=folder,
        best_model_save_path=folder,
        models_save_path=folder / "models" if info.get("keep_models") else None,
    )
    checkpoints = CheckpointCallback(info["checkpoint_freq"], folder / "checkpoints", on_save=on_checkpoint)
    start, start_steps = time.perf_counter(), model.num_timesteps
    model.learn(
        max(info["timesteps"] - model.num_timesteps, 0),
        callback=[evaluation, checkpoints, *callbacks],
        progress_bar=progress_bar,
        reset_num_timesteps=False,
    )
    model.save(folder / "final_model.zip")
    if not evaluation.timesteps or evaluation.timesteps[-1] != model.num_timesteps:
        evaluation.evaluate()
    atomic_write_json(folder / "run.json", {**info, "finished": True, "num_timesteps": model.num_timesteps})
    seconds = time.perf_counter() - start
    return Trained(list(evaluation.timesteps), evaluation.results, model.num_timesteps - start_steps, seconds)


def best_and_final(trained: Trained) -> tuple[float, int, float]:
    """The best mean evaluation return, its step, and the final one."""
    means = [float(np.mean(r)) for r in trained.results]
    k = int(np.argmax(means))
    return means[k], trained.timesteps[k], means[-1]

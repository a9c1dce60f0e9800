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
from troupe_baselines.common.seed_checkpoints import LAST, consistent_checkpoints
from troupe_baselines.seed_group import SeedGroup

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
    settings = dict(timesteps=timesteps, eval_freq=eval_freq, eval_episodes=eval_episodes)
    settings.update(checkpoint_freq=checkpoint_freq, log_formats=list(log_formats))
    info = _run_info(model, env, seed, settings, keep_models, extra_info)
    return TrainingRun(model, factory, Path(folder), info, resumed=False)


def new_group(
    algo: str,
    env: str,
    folders: Sequence[Path],
    *,
    seeds: Sequence[int],
    timesteps: int,
    eval_freq: int,
    eval_episodes: int,
    checkpoint_freq: int,
    hyperparameters: dict[str, Any],
    log_formats: Sequence[str],
    threads: int = 1,
    keep_models: bool = False,
    extra_info: dict[str, Any] | None = None,
) -> tuple[SeedGroup, list[TrainingRun]]:
    """A seed group of ``algo`` on ``env``, one run folder per seed (``folders[s]``), checked and built.

    The runs' folders are those of runs alone, with ``seed_group`` (the
    group's seeds) in run.json; train them with :func:`train_group`.
    """
    cls = ALGORITHMS[algo]
    n_envs = cls.config_class(**hyperparameters).n_envs
    factory = make_env_factory(env)
    group = SeedGroup(cls, training_envs(env, n_envs * len(seeds)), seeds, n_threads=threads, **hyperparameters)
    settings = dict(timesteps=timesteps, eval_freq=eval_freq, eval_episodes=eval_episodes)
    settings.update(checkpoint_freq=checkpoint_freq, log_formats=list(log_formats))
    extra = {**(extra_info or {}), "seed_group": {"seeds": group.seeds, "folders": [Path(f).name for f in folders]}}
    runs = [
        TrainingRun(model, factory, Path(folder), _run_info(model, env, seed, settings, keep_models, extra), False)
        for model, folder, seed in zip(group.runs, folders, group.seeds)
    ]
    return group, runs


def _run_info(
    model: MultiAgentAlgorithm,
    env: str,
    seed: int,
    settings: dict[str, Any],
    keep_models: bool,
    extra_info: dict[str, Any] | None,
) -> dict[str, Any]:
    """run.json of a new run."""
    return {
        "troupe_baselines_version": troupe_baselines.__version__,
        "algorithm": model.name,
        "env": env,
        "task": env,
        "seed": seed,
        **settings,
        "hyperparameters": dataclasses.asdict(model.config),
        **({"keep_models": True} if keep_models else {}),
        **(extra_info or {}),
    }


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
    model, info = run.model, run.info
    evaluation, checkpoints = _start(run, on_checkpoint)
    start, start_steps = time.perf_counter(), model.num_timesteps
    model.learn(
        max(info["timesteps"] - model.num_timesteps, 0),
        callback=[evaluation, checkpoints, *callbacks],
        progress_bar=progress_bar,
        reset_num_timesteps=False,
    )
    return _finish(run, evaluation, start, start_steps)


def train_group(
    group: SeedGroup,
    runs: Sequence[TrainingRun],
    *,
    progress_bar: bool = False,
    on_checkpoint: Callable[[Path], None] | None = None,
    callbacks: Sequence[Sequence[BaseCallback]] | None = None,
) -> list[Trained]:
    """Train the runs of a seed group (``runs[s].model`` is ``group.runs[s]``) to their budget, each in its folder.

    Each folder gets what :func:`train` writes for a run alone; the group
    writes every run's checkpoint at one collection (resume the group with
    :func:`resumed_group`, from any of its folders), then calls
    ``on_checkpoint(first run's checkpoint)``; ``callbacks[s]`` run after run
    ``s``'s evaluation callback.
    """
    evaluations = [_start(run, None)[0] for run in runs]
    start, start_steps = time.perf_counter(), [run.model.num_timesteps for run in runs]
    info = runs[0].info
    extra = callbacks or [[] for _ in runs]
    group.learn(
        max(info["timesteps"] - min(start_steps), 0),
        callbacks=[[evaluation, *more] for evaluation, more in zip(evaluations, extra)],
        progress_bar=progress_bar,
        checkpoint_paths=[run.folder / "checkpoints" / LAST for run in runs],
        checkpoint_freq=info["checkpoint_freq"],
        on_checkpoint=on_checkpoint,
    )
    return [_finish(run, evaluation, start, steps) for run, evaluation, steps in zip(runs, evaluations, start_steps)]


def resumed_group(
    folder: Path,
    *,
    timesteps: int | None = None,
    log_formats: Sequence[str] | None = None,
    threads: int = 1,
    notes: list[str] | None = None,
) -> tuple[SeedGroup, list[TrainingRun]] | None:
    """The seed group that ``folder``'s run trained in, from its runs' last common checkpoint.

    ``None`` if every run finished and no more is asked; ``timesteps`` and
    ``log_formats`` as in :func:`resumed_run`.
    """
    place = read_run_info(folder)["seed_group"]
    folders = [folder.parent / name for name in place["folders"]]
    infos = [read_run_info(f) for f in folders]
    notes = [] if notes is None else notes
    stored = infos[0].get("log_formats", DEFAULT_LOG_FORMATS)
    formats = list(stored if log_formats is None else log_formats)
    if formats != stored:
        notes.append(f"logging to {','.join(formats)} (the runs logged to {','.join(stored)})")
    budget = infos[0]["timesteps"] if timesteps is None else timesteps
    if all(i.get("finished") and budget <= i["num_timesteps"] for i in infos):
        return None
    paths = consistent_checkpoints([f / "checkpoints" for f in folders])
    if paths is None:
        raise UsageError(f"the runs of {folder}'s seed group have no checkpoint in common; nothing to resume")
    info = infos[0]
    envs = training_envs(info["env"], info["hyperparameters"]["n_envs"] * len(folders))
    group = SeedGroup.load_checkpoints(ALGORITHMS[info["algorithm"]], paths, envs, n_threads=threads)
    if timesteps is not None and timesteps <= min(run.num_timesteps for run in group.runs):
        raise UsageError(f"--timesteps {timesteps} is not above the steps that the group has trained; give more")
    if budget != info["timesteps"]:
        notes.append(f"training the group of {folder} to {budget} steps (its budget was {info['timesteps']})")
    factory = make_env_factory(info["env"])
    runs = [
        TrainingRun(model, factory, f, {**i, "timesteps": budget, "log_formats": formats, "finished": False}, True)
        for model, f, i in zip(group.runs, folders, infos)
    ]
    return group, runs


def _start(run: TrainingRun, on_checkpoint: Callable[[Path], None] | None) -> tuple[EvalCallback, CheckpointCallback]:
    """run.json written, the logger pointed at the folder; the evaluation and checkpoint callbacks."""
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
    return evaluation, checkpoints


def _finish(run: TrainingRun, evaluation: EvalCallback, start: float, start_steps: int) -> Trained:
    """The final model and evaluation; run.json marked finished."""
    model, folder, info = run.model, run.folder, run.info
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

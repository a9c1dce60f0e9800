"""Callbacks: periodic evaluation, checkpoints and resumable snapshots.

They plug into SB3's callback machinery (``BaseCallback``/``EventCallback``),
so SB3's ``StopTrainingOnRewardThreshold`` works as ``callback_on_new_best``
of :class:`EvalCallback`.  Frequencies count environment steps.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EventCallback

from troupe_baselines.common.config import check_count
from troupe_baselines.common.env_adapter import VectorAdapter, adapt
from troupe_baselines.common.io import atomic_write, remove_stale_temporaries
from troupe_baselines.common.save_util import restored_callback_state


def crossed(previous: int, now: int, every: int) -> bool:
    return every > 0 and now // every > previous // every


class EvalCallback(EventCallback):
    """Every ``eval_freq`` steps, ``n_eval_episodes`` episodes on ``eval_env``, acting as ``model.evaluate``.

    Logs ``eval/mean_reward``, ``eval/std_reward`` (team return) and
    ``eval/win_rate`` when the env reports ``battle_won``; appends to
    ``<log_path>/evaluations.npz`` (SB3's layout: ``timesteps``, ``results``,
    ``ep_lengths``, plus ``win_rates``) and saves ``best_model.zip`` to
    ``best_model_save_path`` on a new best mean, and the model of every
    evaluation as ``model_<steps>.zip`` to ``models_save_path`` (the paper's
    protocol re-evaluates the models of one chosen step).
    """

    def __init__(
        self,
        eval_env: Any,
        eval_freq: int = 50_000,
        n_eval_episodes: int = 10,
        log_path: str | os.PathLike[str] | None = None,
        best_model_save_path: str | os.PathLike[str] | None = None,
        callback_on_new_best: BaseCallback | None = None,
        eval_at_start: bool = True,
        verbose: int = 0,
        models_save_path: str | os.PathLike[str] | None = None,
    ) -> None:
        super().__init__(callback_on_new_best, verbose=verbose)
        self.eval_env = eval_env
        check_count("eval_freq (steps; 0: only at the start)", eval_freq, ge=0)
        check_count("n_eval_episodes", n_eval_episodes)
        self.eval_freq, self.n_eval_episodes = eval_freq, n_eval_episodes
        self.log_path = None if log_path is None else Path(log_path)
        self.best_model_save_path = None if best_model_save_path is None else Path(best_model_save_path)
        self.eval_at_start = eval_at_start
        self.models_save_path = None if models_save_path is None else Path(models_save_path)
        self.best_mean_reward = -np.inf
        self.last_mean_reward = -np.inf
        self.timesteps: list[int] = []
        self.results: list[list[float]] = []
        self.win_rates: list[float] = []
        self._last_step = 0
        self._seeded = False

    def _init_callback(self) -> None:
        if not isinstance(self.eval_env, VectorAdapter):
            limit = self.model.spaces.episode_limit
            n_envs = self.model.config.n_envs
            self.eval_env = adapt(self.eval_env, limit, n_envs, with_state=False, training=False)
        if self.models_save_path is not None:
            remove_stale_temporaries(self.models_save_path)  # of a write that a kill interrupted
        saved = restored_callback_state(self.model, self)
        if saved is not None:  # a resumed run: go on from the checkpoint, forget evaluations made after it
            self.load_checkpoint_state(saved)
            if self.log_path is not None:
                self._write()
        self._last_step = self.model.num_timesteps

    def checkpoint_state(self) -> dict[str, Any]:
        """What a resumed run needs to evaluate as the uninterrupted one: the evaluations so far and the env's RNG."""
        return {
            "timesteps": self.timesteps,
            "results": self.results,
            "win_rates": self.win_rates,
            "best_mean_reward": self.best_mean_reward,
            "last_mean_reward": self.last_mean_reward,
            "seeded": self._seeded,
            "env_rngs": self.eval_env.rng_states(),
        }

    def load_checkpoint_state(self, state: dict[str, Any]) -> None:
        self.timesteps, self.results = list(state["timesteps"]), [list(r) for r in state["results"]]
        self.win_rates = list(state["win_rates"])
        self.best_mean_reward, self.last_mean_reward = state["best_mean_reward"], state["last_mean_reward"]
        self._seeded = state["seeded"]
        if state["env_rngs"] is not None:
            self.eval_env.set_rng_states(state["env_rngs"])

    def _on_training_start(self) -> None:
        if self.eval_at_start and not self.timesteps:
            self.evaluate()

    def _on_step(self) -> bool:
        now = self.model.num_timesteps
        keep_going = True
        if crossed(self._last_step, now, self.eval_freq):
            keep_going = self.evaluate()
        self._last_step = now
        return keep_going

    def evaluate(self) -> bool:
        # the first evaluation seeds the eval env from the model's seed, so evaluations repeat too
        seed = None
        if not self._seeded and self.model.seed is not None:
            seed, self._seeded = self.model.seed + 1_000_003, True
        result = self.model.evaluate(self.eval_env, self.n_eval_episodes, seed=seed)
        step = self.model.num_timesteps
        self.timesteps.append(step)
        self.results.append(result["returns"])
        mean, std = result["mean_return"], result["std_return"]
        self.last_mean_reward = mean
        self.logger.record("eval/mean_reward", mean)
        self.logger.record("eval/std_reward", std)
        if "win_rate" in result:
            self.win_rates.append(result["win_rate"])
            self.logger.record("eval/win_rate", result["win_rate"])
        self.logger.record("time/total_timesteps", step)
        self.logger.dump(step)  # a row of its own, at the step it was made (as SB3's EvalCallback)
        if self.verbose:
            print(f"eval at {step} steps: team return {mean:.3f} +- {std:.3f}")
        if self.log_path is not None:
            self._write()
        if self.models_save_path is not None:
            self.model.save(self.models_save_path / f"model_{step}.zip")
        keep_going = True
        if mean > self.best_mean_reward:
            self.best_mean_reward = mean
            if self.best_model_save_path is not None:
                self.model.save(self.best_model_save_path / "best_model.zip")
            if self.callback is not None:
                keep_going = self.callback.on_step()
        return keep_going

    def _write(self) -> None:
        arrays = {
            "timesteps": np.array(self.timesteps),
            "results": np.array(self.results),
            "ep_lengths": np.zeros_like(np.array(self.results)),
        }
        if self.win_rates:
            arrays["win_rates"] = np.array(self.win_rates)
        atomic_write(self.log_path / "evaluations.npz", lambda fh: np.savez(fh, **arrays))


class CheckpointCallback(BaseCallback):
    """Every ``save_freq`` steps, a resumable snapshot (model, buffer, RNG states) in ``save_path``.

    ``last.zip`` is always the newest; with ``keep_all`` each snapshot also
    stays as ``model_<steps>.zip``.  ``on_save(path)`` is called after each
    snapshot is written.
    """

    def __init__(
        self,
        save_freq: int,
        save_path: str | os.PathLike[str],
        keep_all: bool = False,
        verbose: int = 0,
        on_save: Callable[[Path], None] | None = None,
    ):
        super().__init__(verbose)
        check_count("save_freq (steps; 0: only at the end)", save_freq, ge=0)
        self.save_freq, self.save_path, self.keep_all = save_freq, Path(save_path), keep_all
        self.on_save = on_save
        self._last_step = 0

    def _init_callback(self) -> None:
        self._last_step = self.model.num_timesteps
        remove_stale_temporaries(self.save_path)  # of a write that a kill interrupted

    def _on_step(self) -> bool:
        now = self.model.num_timesteps
        if crossed(self._last_step, now, self.save_freq):
            self.save()
        self._last_step = now
        return True

    def _on_training_end(self) -> None:
        self.save()

    def save(self) -> Path:
        path = self.model.save_checkpoint(self.save_path / "last.zip")
        if self.keep_all:
            self.model.save_checkpoint(self.save_path / f"model_{self.model.num_timesteps}.zip")
        if self.verbose:
            print(f"checkpoint at {self.model.num_timesteps} steps: {path}")
        if self.on_save is not None:
            self.on_save(path)
        return path

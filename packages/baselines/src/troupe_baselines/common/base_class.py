"""The life cycle every algorithm shares: construct, learn, predict, evaluate (SB3's ``BaseAlgorithm``).

A family (off-policy, on-policy) fills in the hooks: ``_build``, ``_policy_step``,
``_learn_step``.  An :class:`EpisodeRunner` plays the episodes; :mod:`save_util` holds the files.
Arrays keep the agent axis: ``[env, agent, ...]`` acting, ``[episode, time, agent, ...]`` learning.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import deque
from collections.abc import Mapping
from contextlib import nullcontext
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.running_mean_std import RunningMeanStd
from torch import nn

from troupe_baselines.common import save_util
from troupe_baselines.common.config import AlgorithmConfig, check_count, check_hyperparameters
from troupe_baselines.common.env_adapter import VectorAdapter, adapt, check_spaces, env_copies
from troupe_baselines.common.evaluation import evaluate_episodes
from troupe_baselines.common.logger import printing_above_bar
from troupe_baselines.common.observations import pack_observations
from troupe_baselines.common.records import Episodes, Spaces
from troupe_baselines.common.rewards import training_rewards
from troupe_baselines.common.runner import EpisodeRunner
from troupe_baselines.common.stacking import seed_means
from troupe_baselines.common.utils import limited_threads

Self = TypeVar("Self", bound="MultiAgentAlgorithm")


class MultiAgentAlgorithm:
    """Base class: ``learn``, ``predict``, ``evaluate``, ``save``/``load``, parameters and logger, SB3 style.

    Randomness is the model's own: ``rng`` (numpy: acting, sampling batches)
    and ``torch_rng`` (torch: the networks' initial weights, MADDPG's Gumbel
    noise, ...), both from ``seed``; two models in one process do not disturb
    each other or torch's global generator.
    """

    name: ClassVar[str] = "base"
    #: runs this object trains at once: S > 1 only for a seed group's stacked twin (see `troupe_baselines.seed_group`)
    n_seeds: ClassVar[int] = 1
    config_class: ClassVar[type[AlgorithmConfig]]
    uses_state: ClassVar[bool] = True  # whether training reads the env's global state (IA2C and IPPO do not)
    _resume_files: ClassVar[tuple[str, ...]] = ()  # extra files a resumable checkpoint must hold

    def __init__(
        self,
        env: Any = None,
        *,
        seed: int | None = None,
        verbose: int = 0,
        device: str = "cpu",
        episode_limit: int | None = None,
        n_threads: int = 1,
        _spaces: Spaces | None = None,
        **hyperparameters: Any,
    ) -> None:
        check_hyperparameters(type(self).__name__, self.config_class, hyperparameters)
        copies = env_copies(env)
        if copies is not None:  # a vector env brings its copies: n_envs is their number
            if hyperparameters.setdefault("n_envs", copies) != copies:
                raise ValueError(
                    f"{type(self).__name__}: n_envs={hyperparameters['n_envs']} but the vector env has {copies} "
                    f"copies; leave n_envs out (it is taken from the env) or make {hyperparameters['n_envs']} copies"
                )
        self.config = self.config_class(**hyperparameters)
        check_count("n_threads (torch and BLAS threads)", n_threads)
        self.seed, self.verbose, self.device, self.n_threads = seed, verbose, th.device(device), n_threads
        self.runner: EpisodeRunner | None = None
        if env is not None:
            self.runner = self._runner(adapt(env, episode_limit, self.config.n_envs, self.uses_state, training=True))
            _spaces = Spaces.of(self.runner.env)
        elif _spaces is None:
            raise ValueError("give an env (a PettingZoo ParallelEnv, a list of env factories, or an adapter)")
        self.spaces = _spaces
        self.n_agents = len(_spaces.agents)
        self.num_timesteps = self.n_updates = self.n_episodes = 0
        self._n_collections = 0  # collections since learning started (the log interval counts them)
        self._callback: BaseCallback | None = None  # the running learn()'s callbacks (their state is checkpointed)
        self._resumed_state: dict[str, Any] = {}  # what load_checkpoint read for learn() and the callbacks
        self.rng = np.random.default_rng(seed)
        self.reward_rms = RunningMeanStd(shape=())
        with th.random.fork_rng(devices=[]):  # the initial weights from the seed, torch's own generator untouched
            if seed is not None:
                th.manual_seed(seed)
            self._build()
            self.torch_rng = th.Generator()
            self.torch_rng.set_state(th.get_rng_state())  # draws in training continue that stream
        self.logger = Logger(folder=None, output_formats=[HumanOutputFormat(sys.stdout)] if verbose else [])
        self.ep_returns: deque[float] = deque(maxlen=100)

    # ------------------------------------------------------------------ hooks
    def _build(self) -> None:  # create the networks, optimisers and buffers
        raise NotImplementedError

    def _policy_step(self, obs: np.ndarray, avail: np.ndarray, hidden: Any, mode: str) -> tuple[np.ndarray, Any]:
        """Actions ``[env, agent]`` for ``obs [env, agent, obs_dim]``; ``mode`` is explore, evaluate or greedy.

        The policy network's outputs, then :meth:`_actions_from` them (a seed
        group calls the two apart: one stacked network, each run's own choice).
        """
        out, hidden = self.policy.act(obs, hidden)
        return self._actions_from(out, avail, mode), hidden

    def _actions_from(self, out: np.ndarray, avail: np.ndarray, mode: str) -> np.ndarray:
        """Actions ``[env, agent]`` from the policy network's outputs ``[env, agent, action]`` (the model's ``rng``)."""
        raise NotImplementedError

    def _learn_step(self) -> Episodes:  # collect, then train as the family does; returns what was collected
        raise NotImplementedError

    def _modules(self) -> dict[str, nn.Module]:  # every network, by the name its tensors are saved under
        raise NotImplementedError

    def _optimizers(self) -> dict[str, th.optim.Optimizer]:  # every optimiser, by the name its state is saved under
        raise NotImplementedError

    def _resume_extras(self) -> dict[str, bytes]:  # extra files of a resumable checkpoint (a replay buffer, ...)
        return {}

    def _restore_extras(self, extras: dict[str, bytes]) -> None:  # put back what _resume_extras saved
        return None

    def _log_extra(self) -> None:  # record the family's own values before the logger dumps a row
        return None

    # ------------------------------------------------------------------ pieces
    @property
    def env(self) -> VectorAdapter | None:
        """The training envs (``None`` for a model loaded without one)."""
        return None if self.runner is None else self.runner.env

    def _runner(self, adapter: VectorAdapter) -> EpisodeRunner:
        c = self.config
        return EpisodeRunner(adapter, c.hidden_dim, c.use_rnn, c.reward_scalarisation)

    def _collect(self, mode: str = "explore", segment: int | None = None, pieces: bool = False) -> Episodes:
        """One collection from the training envs: the first one plays the episodes of the model's seed."""
        seed = self.seed if self.n_episodes == 0 else None
        return self.runner.run(self._policy_step, mode, seed=seed, segment=segment, pieces=pieces)

    def _reward(self, reward: np.ndarray, filled: np.ndarray) -> th.Tensor:
        """Training rewards ``[B, T, N]`` (see :func:`~troupe_baselines.common.rewards.training_rewards`)."""
        c = self.config
        if self.n_seeds > 1:  # a seed group's stacked twin: each run's rows with its own statistics
            rows = reward.shape[0] // self.n_seeds
            out = np.concatenate(
                [
                    training_rewards(
                        reward[s * rows : (s + 1) * rows],
                        filled[s * rows : (s + 1) * rows],
                        c.team_reward,
                        c.reward_scalarisation,
                        c.standardise_rewards,
                        run.reward_rms,
                    )
                    for s, run in enumerate(self._seed_runs)
                ]
            )
        else:
            out = training_rewards(
                reward, filled, c.team_reward, c.reward_scalarisation, c.standardise_rewards, self.reward_rms
            )
        return th.as_tensor(out, dtype=th.float32, device=self.device)

    def _mean(self, numerator: th.Tensor, denominator: th.Tensor) -> th.Tensor:
        """``numerator.sum() / denominator.sum()``: a loss, or in a seed group each run's (see :func:`seed_means`)."""
        return seed_means(numerator, denominator, self.n_seeds)

    # -------------------------------------------------------------- acting
    def predict(
        self,
        observation: Mapping[str, Any],
        state: np.ndarray | None = None,
        episode_start: bool | np.ndarray | None = None,
        deterministic: bool = True,
        action_masks: Mapping[str, np.ndarray] | None = None,
        evaluation: bool = False,
    ) -> tuple[dict[str, int], np.ndarray | None]:
        """Actions for one env's agents (a dict keyed like ``possible_agents``), and the next recurrent state.

        ``deterministic`` has SB3's meaning: the greedy action, else the
        exploring one; ``evaluation=True`` acts as :meth:`evaluate` does
        instead (value-based agents with ``evaluation_epsilon``, policies
        sampled unless ``evaluation_greedy``).  ``state`` is the recurrent
        state returned by the previous call (``None`` or ``episode_start=True``
        starts afresh); ``action_masks`` defaults to a dict observation's
        ``"action_mask"``; masked actions are never chosen.
        """
        obs, avail = pack_observations(self.spaces, observation, action_masks)
        if episode_start is not None and np.any(episode_start):
            state = None
        hidden = None if state is None else np.asarray(state, dtype=np.float32).reshape(1, self.n_agents, -1)
        mode = "evaluate" if evaluation else "greedy" if deterministic else "explore"
        actions, hidden = self._policy_step(obs, avail, hidden, mode)
        out = {agent: int(actions[0, i]) for i, agent in enumerate(self.spaces.agents) if agent in observation}
        return out, (np.array(hidden[0]) if self.config.use_rnn else None)

    # -------------------------------------------------------------- learning
    def learn(
        self: Self,
        total_timesteps: int,
        callback: BaseCallback | list[BaseCallback] | None = None,
        log_interval: int = 10,
        progress_bar: bool = False,
        reset_num_timesteps: bool = True,
    ) -> Self:
        """Train until ``num_timesteps`` (env steps) reaches ``total_timesteps``, on ``n_threads`` threads.

        Every ``log_interval`` collections the logger dumps a row; then the callbacks run.
        """
        if self.runner is None:
            raise RuntimeError("this model has no env: load it with load(path, env=...) or set_env(env) to train")
        check_count("total_timesteps", total_timesteps, ge=0)
        if reset_num_timesteps:
            self.num_timesteps, self._n_collections = 0, 0
        target = total_timesteps if reset_num_timesteps else self.num_timesteps + total_timesteps
        for key, value in self._resumed_state.pop("pending_log", {}).items():
            self.logger.record(key, value)  # recorded before the checkpoint, not yet dumped
        callback = CallbackList(callback) if isinstance(callback, list) else callback
        self._callback = callback
        if callback is not None:
            callback.init_callback(self)
            callback.on_training_start(locals(), globals())
        bar = None
        if progress_bar:
            from tqdm.auto import tqdm

            bar = tqdm(total=target, initial=min(self.num_timesteps, target), unit="step", desc=self.name)
        start, start_steps = time.perf_counter(), self.num_timesteps
        with limited_threads(self.n_threads), printing_above_bar(self.logger) if bar else nullcontext():
            while self.num_timesteps < target:
                steps = self._count_collection(self._learn_step())
                if bar is not None:
                    bar.update(min(steps, bar.total - bar.n))  # the last episodes may end past the target
                if log_interval and self._n_collections % log_interval == 0:
                    self._dump_logs(start, start_steps)
                if callback is not None:
                    callback.update_locals(locals())
                    if not callback.on_step():
                        break
            if bar is not None:
                bar.close()
            if callback is not None:
                callback.on_training_end()
        self._callback = None
        return self

    def _count_collection(self, episodes: Episodes) -> int:
        """The counters after a collection (steps, episodes, their returns); returns its steps."""
        steps = int(episodes.lengths.sum())
        self.num_timesteps += steps
        finished = episodes.episode_returns
        self.n_episodes += len(finished)
        self.ep_returns.extend(finished.tolist())
        self._n_collections += 1
        return steps

    def _dump_logs(self, start: float, start_steps: int) -> None:
        """One row of the logger: steps, speed, the mean return of the last 100 episodes, the family's values."""
        elapsed = max(time.perf_counter() - start, 1e-9)
        self.logger.record("time/total_timesteps", self.num_timesteps)
        self.logger.record("time/fps", int((self.num_timesteps - start_steps) / elapsed))
        if self.ep_returns:  # segment collection may not have finished an episode yet
            self.logger.record("rollout/ep_rew_mean", float(np.mean(self.ep_returns)))
        self.logger.record("train/n_updates", self.n_updates)
        self._log_extra()
        self.logger.dump(self.num_timesteps)

    # ------------------------------------------------------------ evaluation
    def evaluate(
        self, env: Any, n_episodes: int = 10, episode_limit: int | None = None, seed: int | None = None
    ) -> dict[str, Any]:
        """Evaluation episodes on ``env``: mean and std of the team return, and the win rate if reported.

        ``seed`` reseeds the env first; without it the env's own random stream continues.
        """
        check_count("n_episodes", n_episodes)
        limit = episode_limit or self.spaces.episode_limit
        adapter = adapt(env, limit, self.config.n_envs, with_state=False, training=False)
        check_spaces(self.spaces, adapter, "the evaluation env")
        with limited_threads(self.n_threads):
            return evaluate_episodes(self._runner(adapter), self._policy_step, n_episodes, seed)

    # ---------------------------------------------------------------- parameters, env, logger
    def get_parameters(self) -> dict[str, dict[str, th.Tensor]]:  # {module: state_dict}, networks with parameters
        return save_util.module_states(self._modules())

    def set_parameters(self, parameters: Mapping[str, Mapping[str, th.Tensor]], exact_match: bool = True) -> None:
        save_util.load_module_states(self._modules(), parameters, exact_match)

    def set_logger(self, logger: Logger) -> None:
        self.logger = logger

    def get_env(self) -> VectorAdapter | None:
        return self.env

    def set_env(self, env: Any, training: bool = True) -> None:
        adapter = adapt(env, self.spaces.episode_limit, self.config.n_envs, self.uses_state, training=training)
        check_spaces(self.spaces, adapter, "this model")
        self.runner = self._runner(adapter)

    def get_vec_normalize_env(self) -> None:
        return None

    # ---------------------------------------------------------------- files
    def save(self, path: str | Path) -> Path:
        """The model (networks, optimisers, hyperparameters, counters); see :meth:`save_checkpoint` to resume."""
        return save_util.save_algorithm(self, path)

    @classmethod
    def load(
        cls: type[Self], path: str | Path, env: Any = None, device: str = "cpu", n_threads: int = 1, **overrides: Any
    ) -> Self:
        """A saved model; ``env`` (optional for ``predict``) must match the saved spaces."""
        return save_util.load_algorithm(cls, path, env, device, n_threads, overrides)

    def save_checkpoint(self, path: str | Path) -> Path:
        """A resumable snapshot; see :func:`~troupe_baselines.common.save_util.save_checkpoint`."""
        return save_util.save_checkpoint(self, path)

    @classmethod
    def load_checkpoint(cls: type[Self], path: str | Path, env: Any, device: str = "cpu", n_threads: int = 1) -> Self:
        """A model from :meth:`save_checkpoint`, ready to ``learn(..., reset_num_timesteps=False)``."""
        return save_util.load_checkpoint(cls, path, env, device, n_threads)

    def __repr__(self) -> str:
        defaults = self.config_class()
        changed = {k: v for k, v in dataclasses.asdict(self.config).items() if v != getattr(defaults, k)}
        return f"{type(self).__name__}(agents={list(self.spaces.agents)}, steps={self.num_timesteps}, {changed})"

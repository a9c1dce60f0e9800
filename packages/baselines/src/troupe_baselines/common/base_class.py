"""What every algorithm shares: construction, acting, episode collection, the learn loop, evaluation and I/O.

A family (off-policy, on-policy) subclasses :class:`MultiAgentAlgorithm` and
fills in three hooks: ``_build`` (networks and optimisers), ``_policy_step``
(actions for a batch of observations) and ``_learn_step`` (collect, then
train).  Arrays keep the agent axis explicit: ``[env, agent, ...]`` when
acting, ``[episode, time, agent, ...]`` when learning.
"""

from __future__ import annotations

import dataclasses
import io
import json
import sys
import time
from collections import deque
from collections.abc import Iterator, Mapping
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.running_mean_std import RunningMeanStd
from threadpoolctl import threadpool_limits
from torch import nn

from troupe_baselines.common.buffers import EpisodeBatch
from troupe_baselines.common.config import AlgorithmConfig, check_count
from troupe_baselines.common.env_adapter import MultiAgentEnvAdapter
from troupe_baselines.common.logger import printing_above_bar
from troupe_baselines.common.save_util import ModelFileError, load_model, save_model

Self = TypeVar("Self", bound="MultiAgentAlgorithm")


@dataclasses.dataclass(frozen=True)
class Spaces:
    """What a model must know of its env (saved with it)."""

    agents: tuple[str, ...]
    obs_dim: int
    n_actions: int
    state_dim: int
    episode_limit: int
    agent_actions: tuple[int, ...] = ()  # each agent's own number of actions (the rest is padding)


@dataclasses.dataclass
class Episodes:
    """What one collection played (one row per env), as float arrays with ``T + 1`` observation steps.

    Whole episodes, or with ``segment`` collection (see ``MultiAgentAlgorithm._collect``)
    pieces of episodes: then ``initial_hidden`` is the policy's state at each
    piece's start and ``finished`` says which episodes ended in it.
    """

    batch: EpisodeBatch
    lengths: np.ndarray  # [E] steps of each row
    infos: list[dict]  # the last info of each episode (battle_won, ...)
    reward_scalarisation: str = "sum"
    finished: np.ndarray | None = None  # [E] bool; None: every row is a whole episode
    earlier_returns: np.ndarray | None = None  # [E] the team return each episode had before this piece
    initial_hidden: np.ndarray | None = None  # [E, N, H] the policy's hidden state at each row's start

    @property
    def returns(self) -> np.ndarray:
        """Team return of each row: over time, the sum (or mean) of the agents' rewards."""
        per_step = self.batch.reward.mean(axis=2) if self.reward_scalarisation == "mean" else self.batch.reward.sum(2)
        return per_step.sum(axis=1)

    @property
    def episode_returns(self) -> np.ndarray:
        """Team returns of the episodes that ended in this collection, from their first step."""
        if self.finished is None:
            return self.returns
        return (self.earlier_returns + self.returns)[self.finished]


@dataclasses.dataclass
class _Carry:
    """Where segment collection stopped: the envs' last observations and the policy's state."""

    obs: np.ndarray
    state: np.ndarray
    avail: np.ndarray
    hidden: np.ndarray | None
    returns: np.ndarray  # [E] team return so far of the episode in progress
    steps: np.ndarray  # [E] its steps so far


class MultiAgentAlgorithm:
    """Base class: ``learn``, ``predict``, ``evaluate``, ``save``/``load``, parameters and logger, SB3 style.

    ``common_reward`` algorithms (VDN, QMIX, COMA) train on the team reward
    (the sum of the agents' rewards); the others may train each agent on its own.
    """

    name: ClassVar[str] = "base"
    config_class: ClassVar[type[AlgorithmConfig]]
    defaults: ClassVar[dict[str, Any]] = {}
    requires_common_reward: ClassVar[bool] = False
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
        names = {f.name for f in dataclasses.fields(self.config_class)}
        unknown = sorted(set(hyperparameters) - names)
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown hyperparameter(s) {unknown}; they are {sorted(names)}")
        self.config = self.config_class(**{**self.defaults, **hyperparameters})
        if self.requires_common_reward and not self.config.common_reward:
            raise ValueError(f"{type(self).__name__} learns from the team reward only; common_reward must be True")
        self.seed, self.verbose, self.device = seed, verbose, th.device(device)
        check_count("n_threads (torch and BLAS threads)", n_threads)
        self.n_threads = n_threads
        self.env: MultiAgentEnvAdapter | None = None
        if env is not None:
            self.env = self._adapt(env, episode_limit)
            a = self.env
            spaces = Spaces(
                tuple(a.agents), a.obs_dim, a.n_actions, a.state_dim, a.episode_limit, tuple(a.agent_actions)
            )
        elif _spaces is None:
            raise ValueError("give an env (a PettingZoo ParallelEnv, a list of env factories, or an adapter)")
        else:
            spaces = _spaces
        self.spaces = spaces
        self.n_agents = len(spaces.agents)
        self.num_timesteps = 0
        self.n_updates = 0
        self.n_episodes = 0
        self.rng = np.random.default_rng(seed)
        self._carry: _Carry | None = None  # where segment collection stopped (a checkpoint ends it)
        self._n_collections = 0  # collections since learning started (the log interval counts them)
        self._callback: BaseCallback | None = None  # the running learn()'s callbacks (their state is checkpointed)
        self._resumed_state: dict[str, Any] = {}  # what load_checkpoint read for learn() and the callbacks
        if seed is not None:
            th.manual_seed(seed)
        self.reward_rms = RunningMeanStd(shape=())
        self._build()
        self.logger = Logger(folder=None, output_formats=[HumanOutputFormat(sys.stdout)] if verbose else [])
        self.ep_returns: deque[float] = deque(maxlen=100)

    # ------------------------------------------------------------------ hooks
    def _build(self) -> None:
        """Create the networks, optimisers and buffers."""
        raise NotImplementedError

    def _policy_step(self, obs: np.ndarray, avail: np.ndarray, hidden: Any, mode: str) -> tuple[np.ndarray, Any]:
        """Actions ``[env, agent]`` for ``obs [env, agent, obs_dim]``; ``mode`` is explore, evaluate or greedy."""
        raise NotImplementedError

    def _learn_step(self) -> Episodes:
        """Collect episodes and train on them (as the family does); returns what was collected."""
        raise NotImplementedError

    def _modules(self) -> dict[str, nn.Module]:
        """Every network, by the name its tensors are saved under."""
        raise NotImplementedError

    def _optimizers(self) -> dict[str, th.optim.Optimizer]:
        """Every optimiser, by the name its state is saved under."""
        raise NotImplementedError

    def _resume_extras(self) -> dict[str, bytes]:
        """Extra files of a resumable checkpoint (a replay buffer, ...)."""
        return {}

    def _restore_extras(self, extras: dict[str, bytes]) -> None:
        """Put back what :meth:`_resume_extras` saved."""
        return None

    # ------------------------------------------------------------------ setup
    def _adapt(
        self, env: Any, episode_limit: int | None, training: bool = True, with_state: bool | None = None
    ) -> MultiAgentEnvAdapter:
        """The env as an adapter; training takes ``n_envs`` copies, evaluation any number (one env is fine).

        ``with_state`` (default: whether training reads it) says whether to compute the global state.
        """
        if isinstance(env, MultiAgentEnvAdapter):
            return env
        with_state = self.uses_state if with_state is None else with_state
        if isinstance(env, (list, tuple)):
            return MultiAgentEnvAdapter(env, episode_limit, with_state)
        if callable(env) and not hasattr(env, "reset"):
            return MultiAgentEnvAdapter([env for _ in range(self.config.n_envs)], episode_limit, with_state)
        if training and self.config.n_envs != 1:
            raise ValueError(
                f"{type(self).__name__} steps n_envs={self.config.n_envs} envs together: pass a factory "
                "(a callable making the env) or a list of factories instead of one env, or set n_envs=1"
            )
        return MultiAgentEnvAdapter(env, episode_limit, with_state)

    def _reward(self, reward: np.ndarray, filled: np.ndarray) -> th.Tensor:
        """Training rewards ``[B, T, N]``: the team reward for every agent when ``common_reward``, standardised.

        The team reward is the sum of the agents' rewards, or their mean with
        ``reward_scalarisation="mean"`` (for envs that give every agent the whole
        team reward, as SMAC-lite does).  ``standardise_rewards=True`` divides by
        running statistics (EPyMARL's); ``"batch"`` by the batch's own mean and
        standard deviation, as the paper's appendix B (``delta = 1e-10``).
        """
        c = self.config
        if c.common_reward:
            team = (
                reward.mean(axis=-1, keepdims=True)
                if c.reward_scalarisation == "mean"
                else reward.sum(-1, keepdims=True)
            )
            reward = np.repeat(team, reward.shape[-1], axis=-1)
        if c.standardise_rewards == "batch":
            values = reward[filled]
            reward = (reward - values.mean()) / (values.std() + 1e-10)
        elif c.standardise_rewards:
            self.reward_rms.update(reward[filled].reshape(-1))
            reward = (reward - self.reward_rms.mean) / np.sqrt(self.reward_rms.var + 1e-8)
        return th.as_tensor(reward, dtype=th.float32, device=self.device)

    # -------------------------------------------------------------- acting
    def predict(
        self,
        observation: Mapping[str, Any],
        state: np.ndarray | None = None,
        episode_start: bool | np.ndarray | None = None,
        deterministic: bool = True,
        action_masks: Mapping[str, np.ndarray] | None = None,
    ) -> tuple[dict[str, int], np.ndarray | None]:
        """Actions for one env's agents (a dict keyed like ``possible_agents``), and the next recurrent state.

        ``state`` is the recurrent state returned by the previous call
        (``None`` or ``episode_start=True`` starts afresh); ``action_masks``
        defaults to a dict observation's ``"action_mask"``; masked actions
        are never chosen.
        """
        s = self.spaces
        obs = np.zeros((1, self.n_agents, s.obs_dim), np.float32)
        avail = np.zeros((1, self.n_agents, s.n_actions), bool)
        for i, n in enumerate(s.agent_actions or [s.n_actions] * self.n_agents):
            avail[0, i, :n] = True  # padded actions are never chosen
        for i, agent in enumerate(s.agents):
            if agent not in observation:
                avail[0, i] = False
                avail[0, i, 0] = True
                continue
            value = observation[agent]
            mask = None
            if isinstance(value, Mapping):
                mask, value = value.get("action_mask"), value["observation"]
            if action_masks is not None and agent in action_masks:
                mask = action_masks[agent]
            flat = np.asarray(value, dtype=np.float32).reshape(-1)
            if flat.size > s.obs_dim:
                raise ValueError(
                    f"observation of {agent!r} has {flat.size} values; the model was trained on {s.obs_dim}"
                )
            obs[0, i, : flat.size] = flat
            if mask is not None:
                m = np.asarray(mask, dtype=bool).reshape(-1)
                avail[0, i] = False
                avail[0, i, : m.size] = m
                if not m.any():
                    raise ValueError(f"the action mask of {agent!r} allows no action")
        if episode_start is not None and np.any(episode_start):
            state = None
        hidden = None if state is None else np.asarray(state, dtype=np.float32).reshape(1, self.n_agents, -1)
        actions, hidden = self._policy_step(obs, avail, hidden, "greedy" if deterministic else "explore")
        out = {agent: int(actions[0, i]) for i, agent in enumerate(s.agents) if agent in observation}
        return out, (np.array(hidden[0]) if self.config.use_rnn else None)

    @property
    def evaluation_deterministic(self) -> bool:
        """Whether evaluations act greedily (what ``predict(deterministic=...)`` should get to match them)."""
        return True

    # ------------------------------------------------------------ collecting
    def _collect(
        self,
        mode: str = "explore",
        env: MultiAgentEnvAdapter | None = None,
        seed: int | None = None,
        segment: int | None = None,
    ) -> Episodes:
        """One episode in every env of ``env`` (default: the training env); ``seed`` reseeds the envs first.

        With ``segment`` (training env only) every env plays at most that many
        steps of its episode and the next call goes on where this one stopped,
        as A2C's ``n_steps``; envs whose episode ended are reset first.
        """
        env = env or self.env
        assert env is not None
        E, n = env.n_envs, self.n_agents
        carry = self._carry if segment is not None else None
        if segment is None and env is self.env:
            self._carry = None  # whole episodes reset the training envs: segments start afresh after them
        if carry is None:
            if seed is None and self.n_episodes == 0 and env is self.env and self.seed is not None:
                seed = self.seed
            obs, state, avail = env.reset(None if seed is None else [seed + e for e in range(E)])
            rnn = segment is not None and self.config.use_rnn
            hidden = np.zeros((E, n, self.config.hidden_dim), np.float32) if rnn else None
            earlier, episode_steps = np.zeros(E), np.zeros(E, int)
        else:
            obs, state, avail, hidden = carry.obs, carry.state, carry.avail, carry.hidden
            earlier, episode_steps = carry.returns, carry.steps
            ended = np.flatnonzero(~env.running)
            if ended.size:
                fresh = env.reset(envs=ended)
                for old, new in zip((obs, state, avail), fresh):
                    old[ended] = new[ended]
                earlier[ended], episode_steps[ended] = 0, 0
                if hidden is not None:
                    hidden[ended] = 0
        initial_hidden = None if hidden is None else hidden.copy()
        T = env.episode_limit if segment is None else segment
        ep_obs = np.zeros((E, T + 1, n, env.obs_dim), np.float32)
        ep_state = np.zeros((E, T + 1, env.state_dim), np.float32)
        ep_avail = np.zeros((E, T + 1, n, env.n_actions), bool)
        ep_act = np.zeros((E, T, n), np.int64)
        ep_rew = np.zeros((E, T, n), np.float32)
        ep_term = np.zeros((E, T), bool)
        ep_obs[:, 0], ep_state[:, 0], ep_avail[:, 0] = obs, state, avail
        lengths = np.zeros(E, int)
        infos: list[dict] = [{} for _ in range(E)]
        for t in range(T):
            running = env.running.copy()
            if not running.any():
                break
            actions, hidden = self._policy_step(obs, avail, hidden, mode)
            obs, state, avail, reward, terminated, _truncated, info = env.step(actions)
            live = slice(None) if running.all() else np.flatnonzero(running)  # a slice is the cheaper index
            ep_act[live, t], ep_rew[live, t], ep_term[live, t] = actions[live], reward[live], terminated[live]
            ep_obs[live, t + 1], ep_state[live, t + 1], ep_avail[live, t + 1] = obs[live], state[live], avail[live]
            lengths[live] = t + 1
            for e, step_info in enumerate(info):
                if step_info and running[e]:
                    infos[e] = step_info
        episode_steps += lengths
        if (env.running & (episode_steps >= env.episode_limit)).any():
            raise RuntimeError(
                f"an episode ran past the episode limit of {env.episode_limit} steps; pass episode_limit= to the model"
            )
        t_max = int(lengths.max())
        filled = np.arange(T)[None, :] < lengths[:, None]
        batch = EpisodeBatch(
            ep_obs[:, : t_max + 1],
            ep_state[:, : t_max + 1],
            ep_avail[:, : t_max + 1],
            ep_act[:, :t_max],
            ep_rew[:, :t_max],
            ep_term[:, :t_max],
            filled[:, :t_max],
        )
        episodes = Episodes(batch, lengths, infos, self.config.reward_scalarisation)
        if segment is not None:
            episodes.finished, episodes.earlier_returns, episodes.initial_hidden = ~env.running, earlier, initial_hidden
            hidden = hidden if self.config.use_rnn else None  # an MLP's "hidden" is only its activations
            self._carry = _Carry(obs, state, avail, hidden, earlier + episodes.returns, episode_steps)
        return episodes

    # -------------------------------------------------------------- learning
    def learn(
        self: Self,
        total_timesteps: int,
        callback: BaseCallback | list[BaseCallback] | None = None,
        log_interval: int = 10,
        progress_bar: bool = False,
        reset_num_timesteps: bool = True,
    ) -> Self:
        """Train until ``num_timesteps`` (environment steps) reaches ``total_timesteps``.

        Runs torch and numpy's BLAS on ``n_threads`` threads (restored
        afterwards).  Every ``log_interval`` collections the logger dumps one
        row; then the callbacks run (evaluations dump their own rows).
        """
        if self.env is None:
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
                episodes = self._learn_step()
                steps = int(episodes.lengths.sum())
                self.num_timesteps += steps
                finished = episodes.episode_returns
                self.n_episodes += len(finished)
                self.ep_returns.extend(finished.tolist())
                self._n_collections += 1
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

    def _log_extra(self) -> None:
        return None

    @staticmethod
    def _clip_and_step(optimizer: th.optim.Optimizer, loss: th.Tensor, max_norm: float) -> float:
        optimizer.zero_grad()
        params = [p for g in optimizer.param_groups for p in g["params"]]
        loss.backward(inputs=params)  # no gradients for other networks the loss went through (MADDPG's critic)
        grad_norm = th.nn.utils.clip_grad_norm_(params, max_norm)
        optimizer.step()
        return float(grad_norm)

    @staticmethod
    def _update_target(pairs: list[tuple[nn.Module, nn.Module]], interval: float, n_updates: int) -> None:
        """Hard copy every ``interval`` updates when ``interval > 1``, else Polyak averaging with ``tau = interval``."""
        if interval > 1:
            if n_updates % int(interval) == 0:
                for online, target in pairs:
                    target.load_state_dict(online.state_dict())
            return
        with th.no_grad():
            for online, target in pairs:
                for p, tp in zip(online.parameters(), target.parameters()):
                    tp.mul_(1 - interval).add_(interval * p)

    # ------------------------------------------------------------ evaluation
    def evaluate(
        self, env: Any, n_episodes: int = 10, episode_limit: int | None = None, seed: int | None = None
    ) -> dict[str, Any]:
        """Evaluation episodes on ``env``: mean and std of the team return, and the win rate if reported.

        ``seed`` reseeds the env first; without it the env's own random stream continues.
        """
        check_count("n_episodes", n_episodes)
        adapter = self._adapt(env, episode_limit or self.spaces.episode_limit, training=False, with_state=False)
        self._check_env(adapter, "the evaluation env")
        returns: list[float] = []
        wins: list[bool] = []
        with limited_threads(self.n_threads):
            while len(returns) < n_episodes:
                episodes = self._collect("evaluate", adapter, seed=seed)
                seed = None
                returns.extend(episodes.returns.tolist())
                wins.extend(info["battle_won"] for info in episodes.infos if "battle_won" in info)
        returns = returns[:n_episodes]
        out: dict[str, Any] = {
            "mean_return": float(np.mean(returns)),
            "std_return": float(np.std(returns)),
            "returns": returns,
        }
        if wins:
            out["win_rate"] = float(np.mean(wins[:n_episodes]))
        return out

    # ---------------------------------------------------------------- I/O
    def get_parameters(self) -> dict[str, dict[str, th.Tensor]]:
        """``{module: state_dict}`` of every network with parameters."""
        return {
            name: {k: v.detach().clone() for k, v in m.state_dict().items()}
            for name, m in self._modules().items()
            if m.state_dict()
        }

    def set_parameters(self, parameters: Mapping[str, Mapping[str, th.Tensor]], exact_match: bool = True) -> None:
        current = self.get_parameters()
        if exact_match and set(parameters) != set(current):
            raise ValueError(f"parameters for {sorted(parameters)}, the model has {sorted(current)}")
        modules = self._modules()
        for name, state in parameters.items():
            if name not in modules:
                raise ValueError(f"the model has no module {name!r}; it has {sorted(modules)}")
            try:
                modules[name].load_state_dict(state, strict=exact_match)
            except RuntimeError as err:
                raise ValueError(f"the {name} parameters do not fit this model: {err}") from None

    def set_logger(self, logger: Logger) -> None:
        self.logger = logger

    def get_env(self) -> MultiAgentEnvAdapter | None:
        return self.env

    def set_env(self, env: Any) -> None:
        adapter = self._adapt(env, self.spaces.episode_limit)
        self._check_env(adapter, "this model")
        self.env, self._carry = adapter, None

    def get_vec_normalize_env(self) -> None:
        return None

    def _check_env(self, adapter: MultiAgentEnvAdapter, where: Any) -> None:
        s = self.spaces
        got = (tuple(adapter.agents), adapter.obs_dim, adapter.n_actions, adapter.state_dim)
        if s.agent_actions and tuple(adapter.agent_actions) != s.agent_actions:
            got = (*got, tuple(adapter.agent_actions))
        want = (s.agents, s.obs_dim, s.n_actions, s.state_dim)
        if got != want:
            raise ModelFileError(where, f"was trained on agents/obs/actions/state {want}, the env has {got}")

    def save(self, path: str | Path) -> Path:
        """The model (networks, optimisers, hyperparameters, counters); see :meth:`save_checkpoint` to resume."""
        return self._save(path)

    def _save(self, path: str | Path, extra: dict[str, bytes] | None = None) -> Path:
        import troupe_baselines

        tensors = {f"{name}.{k}": v for name, state in self.get_parameters().items() for k, v in state.items()}
        metadata = {
            "algorithm": self.name,
            "troupe_baselines_version": troupe_baselines.__version__,
            "torch_version": th.__version__,
            "hyperparameters": dataclasses.asdict(self.config),
            "spaces": dataclasses.asdict(self.spaces),
            "num_timesteps": self.num_timesteps,
            "n_updates": self.n_updates,
            "n_episodes": self.n_episodes,
            "seed": self.seed,
            "reward_rms": [float(self.reward_rms.mean), float(self.reward_rms.var), float(self.reward_rms.count)],
        }
        optimizers = {name: opt.state_dict() for name, opt in self._optimizers().items()}
        return save_model(path, metadata, tensors, optimizers, extra)

    @classmethod
    def load(
        cls: type[Self], path: str | Path, env: Any = None, device: str = "cpu", n_threads: int = 1, **overrides: Any
    ) -> Self:
        """A saved model; ``env`` (optional for ``predict``) must match the saved spaces."""
        metadata, tensors, optimizer_state, _ = load_model(path)
        if metadata.get("algorithm") != cls.name:
            raise ModelFileError(
                path, f"holds a {metadata.get('algorithm')!r} model, not {cls.name!r}; load it with that class"
            )
        saved = metadata["spaces"]
        spaces = Spaces(
            **{**saved, "agents": tuple(saved["agents"]), "agent_actions": tuple(saved.get("agent_actions", ()))}
        )
        hyper = {**metadata["hyperparameters"], **overrides}
        try:
            model = cls(None, seed=metadata.get("seed"), device=device, n_threads=n_threads, _spaces=spaces, **hyper)
        except (TypeError, ValueError) as err:
            if overrides:
                raise
            raise ModelFileError(path, f"holds hyperparameters this version refuses ({err})") from None
        if env is not None:
            adapter = model._adapt(env, spaces.episode_limit, training=False)
            model._check_env(adapter, path)
            model.env = adapter
        grouped: dict[str, dict[str, th.Tensor]] = {}
        for key, value in tensors.items():
            name, _, rest = key.partition(".")
            grouped.setdefault(name, {})[rest] = value
        try:
            model.set_parameters(grouped)
        except ValueError as err:
            raise ModelFileError(path, str(err)) from None
        if optimizer_state is not None:
            optimizers = model._optimizers()
            if set(optimizer_state) != set(optimizers):
                raise ModelFileError(path, f"has optimisers {sorted(optimizer_state)}, the model {sorted(optimizers)}")
            for name, opt in optimizers.items():
                opt.load_state_dict(optimizer_state[name])
        model.num_timesteps = metadata.get("num_timesteps", 0)
        model.n_updates = metadata.get("n_updates", 0)
        model.n_episodes = metadata.get("n_episodes", 0)
        mean, var, count = metadata.get("reward_rms", [0.0, 1.0, 1e-4])
        model.reward_rms.mean, model.reward_rms.var, model.reward_rms.count = np.float64(mean), np.float64(var), count
        return model

    # ------------------------------------------------------------- resuming
    def save_checkpoint(self, path: str | Path) -> Path:
        """A resumable snapshot: the model file plus the family's state (a replay buffer) and every RNG state.

        It also holds what the logger recorded but has not dumped, the last
        episodes' returns, and the state of the running ``learn()``'s callbacks
        that have one (an :class:`EvalCallback`'s evaluations and env), so that
        resuming with :meth:`load_checkpoint` continues exactly as the
        uninterrupted run, files included (on CPU, for envs that expose their
        generator, as troupe_envs do).  Whole-episode collection is between
        episodes here; segment collection (``rollout_steps``) is not, and an
        env's state in mid-episode cannot be saved, so a checkpoint ends the
        episodes in progress: the next collection starts new ones, in the
        uninterrupted run as in the resumed one.
        """
        self._carry = None
        state = {
            "rng": self.rng.bit_generator.state,
            "env_rngs": self.env.rng_states() if self.env is not None else None,
            "torch_rng": th.get_rng_state().tolist(),
            "n_collections": self._n_collections,
            "ep_returns": list(self.ep_returns),
            "pending_log": {k: _plain(v) for k, v in self.logger.name_to_value.items() if _plain(v) is not None},
            "callbacks": [[type(cb).__name__, cb.checkpoint_state()] for cb in _resumable(self._callback)],
        }
        extra = {**self._resume_extras(), "resume.json": json.dumps(state).encode()}
        return self._save(path, extra)

    @classmethod
    def load_checkpoint(cls: type[Self], path: str | Path, env: Any, device: str = "cpu", n_threads: int = 1) -> Self:
        """A model from :meth:`save_checkpoint`, ready to ``learn(..., reset_num_timesteps=False)``.

        Callbacks of that ``learn()`` of the kinds the checkpoint saved (an
        :class:`EvalCallback`, ...) take their saved state back, in order.
        """
        model = cls.load(path, env=env, device=device, n_threads=n_threads)
        _, _, _, extras = load_model(path, extra=("resume.json", *cls._resume_files))
        try:
            state = json.loads(extras["resume.json"])
            model._restore_extras(extras)
            model.rng.bit_generator.state = state["rng"]
            if state["env_rngs"] is not None and model.env is not None:
                model.env.set_rng_states(state["env_rngs"])
            th.set_rng_state(th.tensor(state["torch_rng"], dtype=th.uint8))
            model._n_collections = state["n_collections"]
            model.ep_returns.extend(state["ep_returns"])
            model._resumed_state = {"pending_log": state["pending_log"], "callbacks": state["callbacks"]}
        except (KeyError, TypeError, ValueError) as err:
            raise ModelFileError(path, f"has a damaged or older resume state ({type(err).__name__}: {err})") from None
        return model

    def _take_callback_state(self, callback: BaseCallback) -> dict[str, Any] | None:
        """The saved state of the first not yet restored callback of ``callback``'s kind, if the checkpoint has one."""
        saved = self._resumed_state.get("callbacks", [])
        for i, (kind, state) in enumerate(saved):
            if kind == type(callback).__name__:
                del saved[i]
                return state
        return None

    def __repr__(self) -> str:
        defaults = {**dataclasses.asdict(self.config_class()), **self.defaults}
        changed = {k: v for k, v in dataclasses.asdict(self.config).items() if v != defaults[k]}
        return f"{type(self).__name__}(agents={list(self.spaces.agents)}, steps={self.num_timesteps}, {changed})"


@contextmanager
def limited_threads(n_threads: int) -> Iterator[None]:
    """Torch and numpy's BLAS on ``n_threads`` threads inside the block, as they were afterwards.

    The matrices of one collection step are small; a second thread gains
    nothing on them, and when the other core is busy (another run, the envs)
    waiting for it stalls every step by up to milliseconds: QMIX on LBF ran at
    153 steps/s with torch's default of a thread per core on a busy 2-core
    machine, 1,769 on one thread; IA2C on MPE 3x slower beside a second run.
    """
    before = th.get_num_threads()
    th.set_num_threads(n_threads)
    try:
        with threadpool_limits(limits=n_threads, user_api="blas"):
            yield
    finally:
        th.set_num_threads(before)


def buffer_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """Arrays as an ``.npz`` blob (no pickle) for a checkpoint."""
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()


def _plain(value: Any) -> int | float | bool | None:
    """A logged number as a JSON value (``None`` for what is not a number)."""
    if isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, np.generic) and np.ndim(value) == 0:
        return value.item()
    return None


def _resumable(callback: BaseCallback | None) -> list[BaseCallback]:
    """The callbacks under ``callback`` (nested lists too) that have a checkpoint state."""
    if callback is None:
        return []
    if isinstance(callback, CallbackList):
        return [cb for child in callback.callbacks for cb in _resumable(child)]
    return [callback] if hasattr(callback, "checkpoint_state") else []

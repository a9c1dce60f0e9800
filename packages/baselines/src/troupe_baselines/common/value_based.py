"""The off-policy value-based family (IQL, VDN, QMIX): shared collection, learning and I/O.

As in EPyMARL's ``q_learner``: episodes are collected with epsilon-greedy
agents (masked actions are never chosen), stored whole in an episode replay
buffer, and after every collection a batch of episodes trains the agent
network (and the mixer) on 1-step double-Q targets with a target network
updated every ``target_update_interval`` updates (or softly, for values <= 1).
A subclass only chooses its mixer.
"""

from __future__ import annotations

import copy
import dataclasses
import io
import json
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import Logger, make_output_format
from stable_baselines3.common.running_mean_std import RunningMeanStd
from torch import nn

from troupe_baselines.common.buffers import EpisodeReplayBuffer
from troupe_baselines.common.env_adapter import MultiAgentEnvAdapter
from troupe_baselines.common.networks import AgentNetwork
from troupe_baselines.common.save_util import ModelFileError, load_model, save_model

Self = TypeVar("Self", bound="ValueBasedAlgorithm")
BUFFER_ARRAYS = ("obs", "state", "avail", "actions", "reward", "terminated", "filled")


@dataclasses.dataclass
class ValueBasedConfig:
    """Hyperparameters (EPyMARL's names); buffer and batch sizes count episodes."""

    learning_rate: float = 5e-4
    gamma: float = 0.99
    buffer_size: int = 5000
    batch_size: int = 32
    target_update_interval: float = 200
    hidden_dim: int = 64
    use_rnn: bool = False
    share_parameters: bool = True
    add_agent_id: bool = True
    epsilon_start: float = 1.0
    epsilon_finish: float = 0.05
    epsilon_anneal_time: int = 50_000
    evaluation_epsilon: float = 0.0  # exploration during evaluations (EPyMARL's name)
    double_q: bool = True
    grad_norm_clip: float = 10.0
    standardise_rewards: bool = True
    n_envs: int = 1
    mixing_embed_dim: int = 32
    hypernet_layers: int = 2
    hypernet_embed: int = 64


@dataclasses.dataclass(frozen=True)
class Spaces:
    """What a model must know of its env (saved with it)."""

    agents: tuple[str, ...]
    obs_dim: int
    n_actions: int
    state_dim: int
    episode_limit: int
    agent_actions: tuple[int, ...] = ()  # each agent's own number of actions (the rest is padding)


class ValueBasedAlgorithm:
    """Base class: ``learn``, ``predict``, ``save``/``load``, parameters and logger, SB3 style."""

    name: ClassVar[str] = "value_based"
    defaults: ClassVar[dict[str, Any]] = {}

    def __init__(
        self,
        env: Any = None,
        *,
        seed: int | None = None,
        verbose: int = 0,
        device: str = "cpu",
        episode_limit: int | None = None,
        _spaces: Spaces | None = None,
        **hyperparameters: Any,
    ) -> None:
        names = {f.name for f in dataclasses.fields(ValueBasedConfig)}
        unknown = sorted(set(hyperparameters) - names)
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown hyperparameter(s) {unknown}; they are {sorted(names)}")
        self.config = ValueBasedConfig(**{**self.defaults, **hyperparameters})
        self.seed, self.verbose, self.device = seed, verbose, th.device(device)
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
        self.num_timesteps = 0
        self.n_updates = 0
        self.n_episodes = 0
        self.rng = np.random.default_rng(seed)
        if seed is not None:
            th.manual_seed(seed)
        self._build()
        self.logger = Logger(folder=None, output_formats=[make_output_format("stdout", "")] if verbose else [])
        self.ep_returns: deque[float] = deque(maxlen=100)

    # ------------------------------------------------------------------ setup
    def _adapt(self, env: Any, episode_limit: int | None) -> MultiAgentEnvAdapter:
        if isinstance(env, MultiAgentEnvAdapter):
            return env
        if isinstance(env, (list, tuple)):
            return MultiAgentEnvAdapter(env, episode_limit)
        if callable(env) and not hasattr(env, "reset"):
            return MultiAgentEnvAdapter([env for _ in range(self.config.n_envs)], episode_limit)
        if self.config.n_envs != 1:
            raise ValueError("with n_envs > 1 pass a factory (a callable making the env) instead of one env")
        return MultiAgentEnvAdapter(env, episode_limit)

    def _build(self) -> None:
        c, s = self.config, self.spaces
        n = len(s.agents)
        self.policy = AgentNetwork(
            s.obs_dim, s.n_actions, n, c.hidden_dim, c.use_rnn, c.share_parameters, c.add_agent_id
        )
        self.mixer = self.make_mixer(n, s.state_dim)
        self.target_policy = copy.deepcopy(self.policy)
        self.target_mixer = copy.deepcopy(self.mixer) if self.mixer is not None else None
        for module in (self.policy, self.target_policy, self.mixer, self.target_mixer):
            if module is not None:
                module.to(self.device)
        params = list(self.policy.parameters()) + (list(self.mixer.parameters()) if self.mixer is not None else [])
        self.optimizer = th.optim.Adam(params, lr=c.learning_rate)
        self.reward_rms = RunningMeanStd(shape=())
        self.buffer = EpisodeReplayBuffer(c.buffer_size, s.episode_limit, n, s.obs_dim, s.state_dim, s.n_actions)

    def make_mixer(self, n_agents: int, state_dim: int) -> nn.Module | None:
        """The value mixer (``None``: independent learners)."""
        return None

    # -------------------------------------------------------------- acting
    @property
    def epsilon(self) -> float:
        c = self.config
        frac = min(self.num_timesteps / max(c.epsilon_anneal_time, 1), 1.0)
        return c.epsilon_start + frac * (c.epsilon_finish - c.epsilon_start)

    def _q_values(self, obs: np.ndarray, hidden: th.Tensor | None) -> tuple[np.ndarray, th.Tensor]:
        with th.no_grad():
            q, hidden = self.policy(th.as_tensor(obs, device=self.device), hidden)
        return q.cpu().numpy(), hidden

    def _select(self, q: np.ndarray, avail: np.ndarray, epsilon: float) -> np.ndarray:
        """Epsilon-greedy over the available actions; ``q``/``avail`` are ``[env, agent, action]``."""
        masked = np.where(avail, q, -np.inf)
        greedy = masked.argmax(axis=-1)
        if epsilon <= 0:
            return greedy
        explore = self.rng.random(greedy.shape) < epsilon
        # a uniformly random available action: the argmax of random keys over the available ones
        keys = np.where(avail, self.rng.random(avail.shape), -1.0)
        return np.where(explore, keys.argmax(axis=-1), greedy)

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
        obs = np.zeros((1, len(s.agents), s.obs_dim), np.float32)
        avail = np.zeros((1, len(s.agents), s.n_actions), bool)
        for i, n in enumerate(s.agent_actions or [s.n_actions] * len(s.agents)):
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
        hidden = None if state is None else th.as_tensor(state, device=self.device).view(1, len(s.agents), -1)
        q, hidden = self._q_values(obs, hidden)
        actions = self._select(q, avail, 0.0 if deterministic else self.epsilon)[0]
        out = {agent: int(actions[i]) for i, agent in enumerate(s.agents) if agent in observation}
        return out, (hidden.cpu().numpy()[0] if self.config.use_rnn else None)

    # ------------------------------------------------------------ collecting
    def _collect(
        self, epsilon: float, env: MultiAgentEnvAdapter | None = None, store: bool = True, seed: int | None = None
    ) -> tuple[list[float], list[int], list[dict]]:
        """Run one episode in every env of ``env`` (default: the training env); ``seed`` reseeds the envs."""
        env = env or self.env
        assert env is not None
        if seed is None and self.n_episodes == 0 and env is self.env and self.seed is not None:
            seed = self.seed
        seeds = None if seed is None else [seed + e for e in range(env.n_envs)]
        obs, state, avail = env.reset(seeds)
        E, T = env.n_envs, env.episode_limit
        n = len(self.spaces.agents)
        ep_obs = np.zeros((E, T + 1, n, env.obs_dim), np.float32)
        ep_state = np.zeros((E, T + 1, env.state_dim), np.float32)
        ep_avail = np.zeros((E, T + 1, n, env.n_actions), bool)
        ep_act = np.zeros((E, T, n), np.int64)
        ep_rew = np.zeros((E, T), np.float32)
        ep_term = np.zeros((E, T), bool)
        ep_obs[:, 0], ep_state[:, 0], ep_avail[:, 0] = obs, state, avail
        lengths = np.zeros(E, int)
        infos: list[dict] = [{} for _ in range(E)]
        hidden = None
        for t in range(T):
            running = env.running.copy()
            if not running.any():
                break
            q, hidden = self._q_values(obs, hidden)
            actions = self._select(q, avail, epsilon)
            obs, state, avail, reward, terminated, _truncated, info = env.step(actions)
            for e in np.flatnonzero(running):
                ep_act[e, t], ep_rew[e, t], ep_term[e, t] = actions[e], reward[e], terminated[e]
                ep_obs[e, t + 1], ep_state[e, t + 1], ep_avail[e, t + 1] = obs[e], state[e], avail[e]
                lengths[e] = t + 1
                if info[e]:
                    infos[e] = info[e]
        if env.running.any():
            raise RuntimeError(f"an episode ran past the episode limit of {T} steps; pass episode_limit= to the model")
        returns = ep_rew.sum(axis=1).tolist()
        if store:
            for e in range(E):
                L = lengths[e]
                self.buffer.add(
                    ep_obs[e, : L + 1],
                    ep_state[e, : L + 1],
                    ep_avail[e, : L + 1],
                    ep_act[e, :L],
                    ep_rew[e, :L],
                    ep_term[e, :L],
                )
        return returns, lengths.tolist(), infos

    # -------------------------------------------------------------- learning
    def learn(
        self: Self,
        total_timesteps: int,
        callback: BaseCallback | list[BaseCallback] | None = None,
        log_interval: int = 10,
        progress_bar: bool = False,
        reset_num_timesteps: bool = True,
    ) -> Self:
        """Train until ``num_timesteps`` (environment steps) reaches ``total_timesteps``."""
        if self.env is None:
            raise RuntimeError("this model has no env: load it with load(path, env=...) or set_env(env) to train")
        if reset_num_timesteps:
            self.num_timesteps = 0
        target = total_timesteps if reset_num_timesteps else self.num_timesteps + total_timesteps
        callback = CallbackList(callback) if isinstance(callback, list) else callback
        if callback is not None:
            callback.init_callback(self)
            callback.on_training_start(locals(), globals())
        bar = None
        if progress_bar:
            from tqdm.auto import tqdm

            bar = tqdm(total=target, initial=self.num_timesteps, unit="step", desc=self.name)
        start, start_steps = time.perf_counter(), self.num_timesteps
        collections = 0
        while self.num_timesteps < target:
            returns, lengths, _ = self._collect(self.epsilon)
            steps = int(sum(lengths))
            self.num_timesteps += steps
            self.n_episodes += len(returns)
            self.ep_returns.extend(returns)
            collections += 1
            if self.buffer.can_sample(self.config.batch_size):
                loss = self.train()
                self.logger.record("train/loss", loss)
            if bar is not None:
                bar.update(steps)
            if callback is not None:
                callback.update_locals(locals())
                if not callback.on_step():
                    break
            if log_interval and collections % log_interval == 0:
                elapsed = max(time.perf_counter() - start, 1e-9)
                self.logger.record("time/total_timesteps", self.num_timesteps)
                self.logger.record("time/fps", int((self.num_timesteps - start_steps) / elapsed))
                self.logger.record("rollout/ep_rew_mean", float(np.mean(self.ep_returns)))
                self.logger.record("rollout/exploration_rate", self.epsilon)
                self.logger.record("train/n_updates", self.n_updates)
                self.logger.dump(self.num_timesteps)
        if bar is not None:
            bar.close()
        if callback is not None:
            callback.on_training_end()
        return self

    def train(self) -> float:
        """One gradient step on a batch of episodes; returns the loss."""
        c = self.config
        batch = self.buffer.sample(c.batch_size, self.rng)
        dev = self.device
        obs = th.as_tensor(batch.obs, device=dev)
        states = th.as_tensor(batch.state, device=dev)
        avail = th.as_tensor(batch.avail, device=dev)
        actions = th.as_tensor(batch.actions, device=dev)
        reward = batch.reward
        if c.standardise_rewards:
            self.reward_rms.update(reward[batch.filled])
            reward = (reward - self.reward_rms.mean) / np.sqrt(self.reward_rms.var + 1e-8)
        reward = th.as_tensor(reward, dtype=th.float32, device=dev)
        terminated = th.as_tensor(batch.terminated, dtype=th.float32, device=dev)
        mask = th.as_tensor(batch.filled, dtype=th.float32, device=dev)

        q = self._unroll(self.policy, obs)  # [B, T+1, N, A]
        chosen = q[:, :-1].gather(-1, actions.unsqueeze(-1)).squeeze(-1)  # [B, T, N]
        with th.no_grad():
            target_q = self._unroll(self.target_policy, obs)[:, 1:]
            next_avail = avail[:, 1:]
            if c.double_q:
                best = q.detach()[:, 1:].masked_fill(~next_avail, -1e9).argmax(dim=-1, keepdim=True)
                target_max = target_q.gather(-1, best).squeeze(-1)
            else:
                target_max = target_q.masked_fill(~next_avail, -1e9).max(dim=-1).values
        if self.mixer is not None:
            chosen = self.mixer(chosen, states[:, :-1])  # [B, T, 1]
            with th.no_grad():
                target_max = self.target_mixer(target_max, states[:, 1:])
        targets = reward.unsqueeze(-1) + c.gamma * (1 - terminated.unsqueeze(-1)) * target_max
        td = (chosen - targets.detach()) * mask.unsqueeze(-1)
        loss = (td**2).sum() / (mask.sum() * td.shape[-1])
        self.optimizer.zero_grad()
        loss.backward()
        params = [p for g in self.optimizer.param_groups for p in g["params"]]
        grad_norm = th.nn.utils.clip_grad_norm_(params, c.grad_norm_clip)
        self.optimizer.step()
        self.n_updates += 1
        self._update_targets()
        self.logger.record("train/grad_norm", float(grad_norm))
        return float(loss.detach())

    def _unroll(self, net: AgentNetwork, obs: th.Tensor) -> th.Tensor:
        return net.forward_sequence(obs)

    def _update_targets(self) -> None:
        interval = self.config.target_update_interval
        pairs = [(self.policy, self.target_policy)] + (
            [(self.mixer, self.target_mixer)] if self.mixer is not None else []
        )
        if interval > 1:
            if self.n_updates % int(interval) == 0:
                for online, target in pairs:
                    target.load_state_dict(online.state_dict())
        else:
            with th.no_grad():
                for online, target in pairs:
                    for p, tp in zip(online.parameters(), target.parameters()):
                        tp.mul_(1 - interval).add_(interval * p)

    # ------------------------------------------------------------ evaluation
    def evaluate(
        self, env: Any, n_episodes: int = 10, episode_limit: int | None = None, seed: int | None = None
    ) -> dict[str, float]:
        """Evaluation episodes on ``env``: mean and std of the team return, and the win rate if reported.

        Actions are greedy, or epsilon-greedy with ``evaluation_epsilon``; ``seed``
        reseeds the env first, without it the env's own random stream continues.
        """
        adapter = self._adapt(env, episode_limit) if not isinstance(env, MultiAgentEnvAdapter) else env
        returns, wins = [], []
        while len(returns) < n_episodes:
            r, _, infos = self._collect(self.config.evaluation_epsilon, adapter, store=False, seed=seed)
            seed = None
            returns.extend(r)
            wins.extend(info["battle_won"] for info in infos if "battle_won" in info)
        returns = returns[:n_episodes]
        out = {"mean_return": float(np.mean(returns)), "std_return": float(np.std(returns)), "returns": returns}
        if wins:
            out["win_rate"] = float(np.mean(wins[:n_episodes]))
        return out

    # ---------------------------------------------------------------- I/O
    def get_parameters(self) -> dict[str, dict[str, th.Tensor]]:
        """``{module: state_dict}`` of every network with parameters (VDN's sum has none)."""
        modules = {"policy": self.policy, "target_policy": self.target_policy}
        if self.mixer is not None:
            modules.update(mixer=self.mixer, target_mixer=self.target_mixer)
        return {
            name: {k: v.detach().clone() for k, v in m.state_dict().items()}
            for name, m in modules.items()
            if m.state_dict()
        }

    def set_parameters(self, parameters: Mapping[str, Mapping[str, th.Tensor]], exact_match: bool = True) -> None:
        current = self.get_parameters()
        if exact_match and set(parameters) != set(current):
            raise ValueError(f"parameters for {sorted(parameters)}, the model has {sorted(current)}")
        for name, state in parameters.items():
            module = getattr(self, name)
            try:
                module.load_state_dict(state, strict=exact_match)
            except RuntimeError as err:
                raise ValueError(f"the {name} parameters do not fit this model: {err}") from None

    def set_logger(self, logger: Logger) -> None:
        self.logger = logger

    def get_env(self) -> MultiAgentEnvAdapter | None:
        return self.env

    def get_vec_normalize_env(self) -> None:
        return None

    def save(self, path: str | Path) -> Path:
        """The model (networks, optimiser, hyperparameters, counters); see :meth:`save_checkpoint` to resume."""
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
        return save_model(path, metadata, tensors, self.optimizer.state_dict(), extra)

    @classmethod
    def load(cls: type[Self], path: str | Path, env: Any = None, device: str = "cpu", **overrides: Any) -> Self:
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
        model = cls(None, seed=metadata.get("seed"), device=device, _spaces=spaces, **hyper)
        if env is not None:
            adapter = model._adapt(env, spaces.episode_limit)
            got = (tuple(adapter.agents), adapter.obs_dim, adapter.n_actions, adapter.state_dim)
            if spaces.agent_actions and tuple(adapter.agent_actions) != spaces.agent_actions:
                got = (*got, tuple(adapter.agent_actions))
            want = (spaces.agents, spaces.obs_dim, spaces.n_actions, spaces.state_dim)
            if got != want:
                raise ModelFileError(path, f"was trained on agents/obs/actions/state {want}, the env has {got}")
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
            model.optimizer.load_state_dict(optimizer_state)
        model.num_timesteps = metadata.get("num_timesteps", 0)
        model.n_updates = metadata.get("n_updates", 0)
        model.n_episodes = metadata.get("n_episodes", 0)
        mean, var, count = metadata.get("reward_rms", [0.0, 1.0, 1e-4])
        model.reward_rms.mean, model.reward_rms.var, model.reward_rms.count = np.float64(mean), np.float64(var), count
        return model

    # ------------------------------------------------------------- resuming
    def save_checkpoint(self, path: str | Path) -> Path:
        """A resumable snapshot: the model file plus the replay buffer and every RNG state.

        Taken between collections, so the envs are between episodes; resuming with
        :meth:`load_checkpoint` continues exactly as the uninterrupted run (on CPU,
        for envs that expose their generator, as troupe_envs do).
        """
        buffer = io.BytesIO()
        b = self.buffer
        np.savez(buffer, **{n: getattr(b, n) for n in BUFFER_ARRAYS})
        state = {
            "buffer": {"pos": b.pos, "size": b.size, "ranges": b._ranges},
            "rng": self.rng.bit_generator.state,
            "env_rngs": self.env.rng_states() if self.env is not None else None,
            "torch_rng": th.get_rng_state().tolist(),
        }
        extra = {"buffer.npz": buffer.getvalue(), "resume.json": json.dumps(state).encode()}
        return self._save(path, extra)

    @classmethod
    def load_checkpoint(cls: type[Self], path: str | Path, env: Any, device: str = "cpu") -> Self:
        """A model from :meth:`save_checkpoint`, ready to ``learn(..., reset_num_timesteps=False)``."""
        model = cls.load(path, env=env, device=device)
        _, _, _, extras = load_model(path, extra=("buffer.npz", "resume.json"))
        state = json.loads(extras["resume.json"])
        with np.load(io.BytesIO(extras["buffer.npz"]), allow_pickle=False) as arrays:
            for name in BUFFER_ARRAYS:
                setattr(model.buffer, name, arrays[name].copy())
        model.buffer.pos, model.buffer.size = state["buffer"]["pos"], state["buffer"]["size"]
        model.buffer._ranges = state["buffer"]["ranges"]
        model.rng.bit_generator.state = state["rng"]
        if state["env_rngs"] is not None and model.env is not None:
            model.env.set_rng_states(state["env_rngs"])
        th.set_rng_state(th.tensor(state["torch_rng"], dtype=th.uint8))
        return model

    def __repr__(self) -> str:
        defaults = {**dataclasses.asdict(ValueBasedConfig()), **self.defaults}
        changed = {k: v for k, v in dataclasses.asdict(self.config).items() if v != defaults[k]}
        return f"{type(self).__name__}(agents={list(self.spaces.agents)}, steps={self.num_timesteps}, {changed})"

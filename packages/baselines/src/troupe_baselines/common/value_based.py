"""The value-based learners (IQL, VDN, QMIX): epsilon-greedy agents and 1-step double-Q targets.

As in EPyMARL's ``q_learner``: episodes are collected with epsilon-greedy
agents (masked actions are never chosen), and each update trains the agent
network (and the mixer) on a batch of whole episodes against a target network
updated every ``target_update_interval`` updates (or softly, for values <= 1).
A subclass only chooses its mixer (``make_mixer``: QMIX's in ``qmix.py``,
VDN's in ``vdn.py``, none for IQL); the loss is :meth:`ValueBasedAlgorithm.train`.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import torch as th
from torch import nn

from troupe_baselines.common.config import hyperparameter
from troupe_baselines.common.distributions import linear_epsilon, with_random_actions
from troupe_baselines.common.networks import AgentNetwork
from troupe_baselines.common.off_policy import OffPolicyAlgorithm, OffPolicyConfig
from troupe_baselines.common.utils import clip_and_step, logged_value, update_target


@dataclasses.dataclass
class ValueBasedConfig(OffPolicyConfig):
    """Hyperparameters (EPyMARL's names); buffer and batch sizes count episodes."""

    epsilon_start: float = hyperparameter(1.0, ge=0, le=1)
    epsilon_finish: float = hyperparameter(0.05, ge=0, le=1)
    epsilon_anneal_time: int = hyperparameter(50_000, ge=0)  # steps (0: epsilon_finish from the start)
    evaluation_epsilon: float = hyperparameter(0.05, ge=0, le=1)  # exploration in evaluations (see the README)
    double_q: bool = True


class ValueBasedAlgorithm(OffPolicyAlgorithm):
    """Q-learning on whole episodes; ``make_mixer`` says how agent utilities combine (none for IQL)."""

    config_class: type[ValueBasedConfig]

    def _build(self) -> None:
        c, s = self.config, self.spaces
        n = self.n_agents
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
        self.buffer = self._make_buffer()
        self.target_cache = self._make_target_cache((n, s.n_actions))  # the target network's Q-values

    def make_mixer(self, n_agents: int, state_dim: int) -> nn.Module | None:
        """The value mixer (``None``: independent learners)."""
        return None

    def _modules(self) -> dict[str, nn.Module]:
        modules = {"policy": self.policy, "target_policy": self.target_policy}
        if self.mixer is not None:
            modules.update(mixer=self.mixer, target_mixer=self.target_mixer)
        return modules

    def _optimizers(self) -> dict[str, th.optim.Optimizer]:
        return {"optimizer": self.optimizer}

    # -------------------------------------------------------------- acting
    @property
    def epsilon(self) -> float:
        c = self.config
        return linear_epsilon(c.epsilon_start, c.epsilon_finish, c.epsilon_anneal_time, self.num_timesteps)

    def _actions_from(self, q: np.ndarray, avail: np.ndarray, mode: str) -> np.ndarray:
        """Epsilon-greedy over the available actions (epsilon 0 when greedy, ``evaluation_epsilon`` in evaluations)."""
        epsilon = {"explore": self.epsilon, "evaluate": self.config.evaluation_epsilon, "greedy": 0.0}[mode]
        return self._select(q, avail, epsilon)

    def _select(self, q: np.ndarray, avail: np.ndarray, epsilon: float) -> np.ndarray:
        """Epsilon-greedy over the available actions; ``q``/``avail`` are ``[env, agent, action]``."""
        return with_random_actions(np.where(avail, q, -np.inf).argmax(axis=-1), avail, epsilon, self.rng)

    def _log_extra(self) -> None:
        super()._log_extra()
        self.logger.record("rollout/exploration_rate", self.epsilon)

    # -------------------------------------------------------------- learning
    def train(self) -> float | np.ndarray:
        """One gradient step on a batch of episodes; returns the loss."""
        c = self.config
        batch = self.buffer.sample(c.batch_size, self.rng)
        dev = self.device
        obs = th.as_tensor(batch.obs, device=dev)
        states = th.as_tensor(batch.state, device=dev)
        avail = th.as_tensor(batch.avail, device=dev)
        actions = th.as_tensor(batch.actions, device=dev)
        reward = self._reward(batch.reward, batch.filled)  # [B, T, N]: the team's, or each agent's own
        if self.mixer is not None:
            reward = reward[..., :1]  # the team reward, [B, T, 1]
        terminated = th.as_tensor(batch.terminated, dtype=th.float32, device=dev)
        mask = th.as_tensor(batch.filled, dtype=th.float32, device=dev)

        q = self.policy.forward_sequence(obs)  # [B, T+1, N, A]
        chosen = q[:, :-1].gather(-1, actions.unsqueeze(-1)).squeeze(-1)  # [B, T, N]
        with th.no_grad():
            target_q = self._target_values(
                batch, q.shape[1] - 1, lambda rows: self.target_policy.forward_sequence(obs[rows])[:, 1:]
            )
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
        targets = reward + c.gamma * (1 - terminated.unsqueeze(-1)) * target_max
        td = (chosen - targets.detach()) * mask.unsqueeze(-1)
        loss = self._mean(td**2, mask.unsqueeze(-1).expand_as(td))
        grad_norm = clip_and_step(self.optimizer, loss, c.grad_norm_clip)
        self.n_updates += 1
        pairs = [(self.policy, self.target_policy)]
        if self.mixer is not None:
            pairs.append((self.mixer, self.target_mixer))
        update_target(pairs, c.target_update_interval, self.n_updates)
        self.logger.record("train/grad_norm", grad_norm)
        return logged_value(loss)

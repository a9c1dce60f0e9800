"""The on-policy actor-critic family (IA2C, Central-V, IPPO, MAPPO, COMA): collection, actors and critics.

As EPyMARL's parallel runner and actor-critic learners: ``n_envs`` envs (10)
each play one episode (or a ``rollout_steps`` segment) with the stochastic
policy, then one update trains on what they played.  This module holds what
the algorithms share: the actor network, a critic with a target critic
(Polyak ``tau = target_update_interval``, or a hard copy every N updates),
its n-step (``q_nstep``) or TD(lambda) (``td_lambda``) targets, the critic's
regression step and the policy's log-probabilities.  The update rules are
the algorithms' own: the A2C actor update in ``ia2c.py`` (IA2C, Central-V),
the clipped PPO update in ``ippo.py`` (IPPO, MAPPO), COMA's counterfactual
update in ``coma.py``.  What the critic sees is ``critic_sees``: the agent's
own observation (IA2C, IPPO) or the global state (Central-V, MAPPO).
"""

from __future__ import annotations

import copy
import dataclasses
from typing import ClassVar, Literal

import numpy as np
import torch as th
from torch import nn
from torch.nn import functional as F

from troupe_baselines.common.base_class import MultiAgentAlgorithm
from troupe_baselines.common.config import AlgorithmConfig, hyperparameter
from troupe_baselines.common.distributions import masked_logits
from troupe_baselines.common.networks import AgentNetwork, CriticNetwork, with_agent_ids
from troupe_baselines.common.records import Episodes
from troupe_baselines.common.returns import lambda_returns, nstep_returns
from troupe_baselines.common.stochastic_policy import StochasticPolicyMixin
from troupe_baselines.common.utils import clip_and_step, logged_value


@dataclasses.dataclass
class OnPolicyConfig(AlgorithmConfig):
    """Hyperparameters (EPyMARL's names); one update per collection of ``n_envs`` episodes."""

    n_envs: int = 10  # EPyMARL's batch_size_run: episodes per update
    hidden_dim: int = 128
    use_rnn: bool = True
    entropy_coef: float = hyperparameter(0.001, ge=0)
    q_nstep: int = hyperparameter(5, ge=1)
    td_lambda: float | None = hyperparameter(None, ge=0, le=1)  # a value: TD(lambda) critic targets, not n-step
    target_update_interval: float = hyperparameter(0.01, gt=0)  # <= 1: Polyak tau; > 1: hard copy every N updates
    evaluation_greedy: bool = False  # evaluations sample the policy, as EPyMARL's (True: its most likely action)
    # None: whole episodes (EPyMARL); k: k steps per env per update (A2C's n_steps)
    rollout_steps: int | None = hyperparameter(None, ge=1)


class OnPolicyAlgorithm(StochasticPolicyMixin, MultiAgentAlgorithm):
    """Decentralised stochastic actors and a critic; each algorithm's ``train`` is its update rule."""

    config_class: type[OnPolicyConfig]
    critic_sees: ClassVar[Literal["observation", "state"]] = "observation"

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        cls.uses_state = cls.critic_sees == "state"  # whether training reads the env's global state

    # ------------------------------------------------------------------ setup
    def _build(self) -> None:
        c, s = self.config, self.spaces
        self.policy = AgentNetwork(
            s.obs_dim, s.n_actions, self.n_agents, c.hidden_dim, c.use_rnn, c.share_parameters, c.add_agent_id
        ).to(self.device)
        self.critic = self.make_critic().to(self.device)
        self.target_critic = copy.deepcopy(self.critic)
        self.actor_optimizer = th.optim.Adam(self.policy.parameters(), lr=c.learning_rate)
        self.critic_optimizer = th.optim.Adam(self.critic.parameters(), lr=c.learning_rate)
        self.agent_ids = th.eye(self.n_agents, device=self.device)

    def make_critic(self) -> nn.Module:
        """``V``: the agent's own observation or the state (and the agent id when shared) -> one value per agent."""
        c, s = self.config, self.spaces
        seen = s.obs_dim if self.critic_sees == "observation" else s.state_dim
        in_dim = seen + (self.n_agents if c.share_parameters else 0)
        return CriticNetwork(in_dim, 1, self.n_agents, c.hidden_dim, c.share_parameters)

    def critic_features(self, obs: th.Tensor, states: th.Tensor) -> th.Tensor:
        """The critic's inputs ``[B, T+1, N, .]`` from ``obs [B, T+1, N, D]`` and ``states [B, T+1, S]``."""
        if self.critic_sees == "state":
            obs = states.unsqueeze(-2).expand(*states.shape[:-1], self.n_agents, -1)
        return self._with_id(obs)

    def _with_id(self, x: th.Tensor) -> th.Tensor:
        """``x [..., N, .]`` with each agent's one-hot id appended when the critic is shared."""
        return with_agent_ids(x, self.agent_ids) if self.config.share_parameters else x

    def _modules(self) -> dict[str, nn.Module]:
        return {"policy": self.policy, "critic": self.critic, "target_critic": self.target_critic}

    def _optimizers(self) -> dict[str, th.optim.Optimizer]:
        return {"actor": self.actor_optimizer, "critic": self.critic_optimizer}

    # -------------------------------------------------------------- learning
    def _learn_step(self) -> Episodes:
        episodes = self._collect("explore", segment=self.config.rollout_steps, pieces=True)
        self.logger.record("train/loss", self.train(episodes))
        return episodes

    def train(self, episodes: Episodes) -> float | np.ndarray:
        """One update on the episodes just collected; returns the actor loss."""
        raise NotImplementedError

    def _tensors(self, episodes: Episodes) -> dict[str, th.Tensor]:
        """The collection as tensors, with ``hidden0`` (the actors' state at each row's start) for segments."""
        dev, batch = self.device, episodes.batch
        b = {
            "obs": th.as_tensor(batch.obs, device=dev),
            "state": th.as_tensor(batch.state, device=dev),
            "avail": th.as_tensor(batch.avail, device=dev),
            "actions": th.as_tensor(batch.actions, device=dev),
            "terminated": th.as_tensor(batch.terminated, device=dev),
            "mask": th.as_tensor(batch.filled, dtype=th.float32, device=dev)
            .unsqueeze(-1)
            .expand(-1, -1, self.n_agents),
            "lengths": th.as_tensor(batch.filled.sum(axis=1), device=dev),
        }
        if episodes.initial_hidden is not None:
            b["hidden0"] = th.as_tensor(episodes.initial_hidden, device=dev)
        return b

    def _logits(self, b: dict[str, th.Tensor]) -> th.Tensor:
        """The policy's masked logits ``[B, T+1, N, A]`` over the collection."""
        return masked_logits(self.policy.forward_sequence(b["obs"], b.get("hidden0")), b["avail"])

    @staticmethod
    def _log_probs(logits: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Log-probabilities of ``actions`` under ``logits [B, T, N, A]`` and the policy entropies, ``[B, T, N]``."""
        log_pi = F.log_softmax(logits, dim=-1)
        taken = log_pi.gather(-1, actions.unsqueeze(-1)).squeeze(-1)
        entropy = -(log_pi.exp() * log_pi).sum(dim=-1)
        return taken, entropy

    def _critic_targets(self, rewards: th.Tensor, values: th.Tensor, b: dict[str, th.Tensor]) -> th.Tensor:
        """n-step returns, or TD(lambda) returns with ``td_lambda``, from the target values ``[B, T+1, N]``."""
        c = self.config
        if c.td_lambda is not None:
            return lambda_returns(rewards, values, b["terminated"], b["lengths"], c.gamma, c.td_lambda)
        return nstep_returns(rewards, values, b["terminated"], b["lengths"], c.gamma, c.q_nstep)

    def _fit_critic(
        self, targets: th.Tensor, values: th.Tensor, mask: th.Tensor
    ) -> tuple[th.Tensor, float | np.ndarray]:
        """One regression step of the critic towards ``targets``; returns the masked errors and the loss."""
        td = (targets - values) * mask
        loss = self._mean(td**2, mask)
        clip_and_step(self.critic_optimizer, loss, self.config.grad_norm_clip)
        return td.detach(), logged_value(loss)

    def _critic_step(self, rewards: th.Tensor, b: dict[str, th.Tensor]) -> tuple[th.Tensor, float | np.ndarray]:
        """One update of ``V``; returns the advantages (targets minus the values before the update) and the loss."""
        inputs = self.critic_features(b["obs"], b["state"])
        with th.no_grad():
            targets = self._critic_targets(rewards, self.target_critic(inputs).squeeze(-1), b)
        return self._fit_critic(targets, self.critic(inputs).squeeze(-1)[:, :-1], b["mask"])

    def _actor_step(self, loss: th.Tensor, entropy: th.Tensor, mask: th.Tensor) -> float | np.ndarray:
        """One step of the actor on ``loss``; logs the entropy and gradient norm; returns the loss."""
        grad_norm = clip_and_step(self.actor_optimizer, loss, self.config.grad_norm_clip)
        self.logger.record("train/entropy", logged_value(self._mean(entropy.detach() * mask, mask)))
        self.logger.record("train/actor_grad_norm", grad_norm)
        return logged_value(loss)

"""The on-policy actor-critic family (IA2C, Central-V, IPPO, MAPPO; COMA builds on it).

As EPyMARL's parallel runner and ``actor_critic_learner``/``ppo_learner``:
``n_envs`` envs (10) each play one episode with the stochastic policy, then
one update trains on those episodes.  The critic learns n-step returns
(``q_nstep``) or TD(lambda) returns (``td_lambda``) against a target critic
(Polyak ``tau = target_update_interval``, or a hard copy every N updates);
the actor follows ``advantage * log pi + entropy_coef * entropy``, and with
``eps_clip`` the clipped PPO surrogate over ``epochs`` passes.  A subclass
only says what the critic sees (``critic_inputs``).
"""

from __future__ import annotations

import copy
import dataclasses

import torch as th
from torch import nn
from torch.nn import functional as F

from troupe_baselines.common.base_class import Episodes, MultiAgentAlgorithm
from troupe_baselines.common.config import AlgorithmConfig, hyperparameter
from troupe_baselines.common.networks import AgentNetwork, CriticNetwork
from troupe_baselines.common.returns import lambda_returns, nstep_returns
from troupe_baselines.common.stochastic_policy import StochasticPolicyMixin

MASKED_LOGIT = -1e10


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
    epochs: int = hyperparameter(1, ge=1)
    eps_clip: float | None = hyperparameter(None, gt=0, le=1)  # PPO's ratio clip; None: plain policy gradient
    evaluation_greedy: bool = False  # evaluations sample the policy, as EPyMARL's (True: its most likely action)
    # None: whole episodes (EPyMARL); k: k steps per env per update (A2C's n_steps)
    rollout_steps: int | None = hyperparameter(None, ge=1)


def masked_logits(logits: th.Tensor, avail: th.Tensor) -> th.Tensor:
    return logits.masked_fill(~avail, MASKED_LOGIT)


class OnPolicyAlgorithm(StochasticPolicyMixin, MultiAgentAlgorithm):
    """Decentralised stochastic actors and a critic; subclasses define ``critic_inputs``."""

    name = "on_policy"
    config_class = OnPolicyConfig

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
        c = self.config
        return CriticNetwork(self.critic_input_dim(), 1, self.n_agents, c.hidden_dim, c.share_parameters)

    def critic_input_dim(self) -> int:
        raise NotImplementedError

    def critic_inputs(self, obs: th.Tensor, states: th.Tensor) -> th.Tensor:
        """``[B, T+1, N, critic_input_dim]`` from ``obs [B, T+1, N, D]`` and ``states [B, T+1, S]``."""
        raise NotImplementedError

    def _with_id(self, x: th.Tensor) -> th.Tensor:
        if not self.config.share_parameters:
            return x
        return th.cat([x, self.agent_ids.expand(*x.shape[:-2], -1, -1)], dim=-1)

    def _modules(self) -> dict[str, nn.Module]:
        return {"policy": self.policy, "critic": self.critic, "target_critic": self.target_critic}

    def _optimizers(self) -> dict[str, th.optim.Optimizer]:
        return {"actor": self.actor_optimizer, "critic": self.critic_optimizer}

    # -------------------------------------------------------------- learning
    def _learn_step(self) -> Episodes:
        episodes = self._collect("explore", segment=self.config.rollout_steps)
        self.logger.record("train/loss", self.train(episodes))
        return episodes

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

    def _critic_targets(self, rewards: th.Tensor, values: th.Tensor, b: dict[str, th.Tensor]) -> th.Tensor:
        c = self.config
        if c.td_lambda is not None:
            return lambda_returns(rewards, values, b["terminated"], b["lengths"], c.gamma, c.td_lambda)
        return nstep_returns(rewards, values, b["terminated"], b["lengths"], c.gamma, c.q_nstep)

    def _log_probs(self, b: dict[str, th.Tensor]) -> tuple[th.Tensor, th.Tensor]:
        """Log-probabilities of the taken actions and the policy entropies, ``[B, T, N]`` each."""
        logits = masked_logits(self.policy.forward_sequence(b["obs"], b.get("hidden0")), b["avail"])[:, :-1]
        log_pi = F.log_softmax(logits, dim=-1)
        taken = log_pi.gather(-1, b["actions"].unsqueeze(-1)).squeeze(-1)
        entropy = -(log_pi.exp() * log_pi).sum(dim=-1)
        return taken, entropy

    def _critic_step(self, rewards: th.Tensor, b: dict[str, th.Tensor]) -> tuple[th.Tensor, float]:
        """One critic update; returns the advantages (targets minus the values before the update)."""
        inputs = self.critic_inputs(b["obs"], b["state"])
        with th.no_grad():
            targets = self._critic_targets(rewards, self.target_critic(inputs).squeeze(-1), b)
        values = self.critic(inputs).squeeze(-1)[:, :-1]
        mask = b["mask"]
        td = (targets - values) * mask
        loss = (td**2).sum() / mask.sum()
        self._clip_and_step(self.critic_optimizer, loss, self.config.grad_norm_clip)
        return td.detach(), float(loss.detach())

    def _actor_step(self, advantages: th.Tensor, old_log_pi: th.Tensor | None, b: dict[str, th.Tensor]) -> float:
        c = self.config
        log_pi, entropy = self._log_probs(b)
        if c.eps_clip is None:
            surrogate = advantages * log_pi
        else:
            ratio = th.exp(log_pi - old_log_pi)
            clipped = th.clamp(ratio, 1 - c.eps_clip, 1 + c.eps_clip)
            surrogate = th.minimum(ratio * advantages, clipped * advantages)
        mask = b["mask"]
        loss = -((surrogate + c.entropy_coef * entropy) * mask).sum() / mask.sum()
        grad_norm = self._clip_and_step(self.actor_optimizer, loss, c.grad_norm_clip)
        self.logger.record("train/entropy", float((entropy.detach() * mask).sum() / mask.sum()))
        self.logger.record("train/actor_grad_norm", grad_norm)
        return float(loss.detach())

    def train(self, episodes: Episodes) -> float:
        """One update on the episodes just collected; returns the actor loss."""
        c = self.config
        b = self._tensors(episodes)
        rewards = self._reward(episodes.batch.reward, episodes.batch.filled)
        old_log_pi = None
        if c.eps_clip is not None:
            with th.no_grad():
                old_log_pi = self._log_probs(b)[0]
        for _ in range(c.epochs):
            advantages, critic_loss = self._critic_step(rewards, b)
            actor_loss = self._actor_step(advantages, old_log_pi, b)
        self.n_updates += 1
        self._update_target([(self.critic, self.target_critic)], c.target_update_interval, self.n_updates)
        self.logger.record("train/critic_loss", critic_loss)
        return actor_loss

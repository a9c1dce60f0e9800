"""MADDPG (Lowe et al. 2017) for discrete actions: centralised critics, Gumbel-softmax actors.

Each agent ``i`` has a critic ``Q_i(s, u_1..u_N)`` on the global state (or, with
``critic_inputs="observations"``, every agent's observation, as the original) and the
joint one-hot action (one shared network with the agent id by default, or one
per agent), trained on its own reward: general-sum tasks work, and with
``common_reward`` every agent learns the team reward.  The actor of ``i``
maximises ``Q_i`` with its own action replaced by a straight-through
Gumbel-softmax sample and the others' actions taken from the buffer (or, with
``actor_others="policy"``, sampled from their current policies), plus
``actor_reg`` times the squared logits.  Off-policy with whole episodes,
target networks for actors and critics.  Exploring agents sample their policy
and take a random action with a chance annealed from 1 to 0.05, as the paper's
appendix D says.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Literal

import torch as th
from torch import nn
from torch.nn import functional as F

from troupe_baselines.common.config import OwnRewardsConfig, hyperparameter
from troupe_baselines.common.distributions import gumbel_softmax, linear_epsilon, masked_logits
from troupe_baselines.common.networks import AgentNetwork, CriticNetwork, with_agent_ids
from troupe_baselines.common.off_policy import OffPolicyAlgorithm, OffPolicyConfig
from troupe_baselines.common.stochastic_policy import StochasticPolicyMixin
from troupe_baselines.common.utils import clip_and_step, update_target


@dataclasses.dataclass
class MADDPGConfig(OffPolicyConfig, OwnRewardsConfig):
    """Hyperparameters (EPyMARL's names); buffer and batch sizes count episodes.

    The defaults are EPyMARL's first release (commit 4bcbb1c, published with
    the paper: MLP actors, batch 16, soft targets, rewards standardised per batch)
    with two values from the paper's appendix D: learning rate 7e-4 (the top of
    its range) and epsilon-greedy exploration from 1 to 0.05.  Later EPyMARL
    configs (GRU actors, batch 32, hard targets every 200 updates) learn Spread
    more slowly (see the README).
    """

    learning_rate: float = 7e-4
    buffer_size: int = 50_000
    batch_size: int = 16
    target_update_interval: float = 0.01
    standardise_rewards: bool | Literal["batch"] = "batch"
    hidden_dim: int = 128
    use_rnn: bool = False
    # what the critics see beside the joint action: the state, or every agent's observation joined
    critic_inputs: Literal["state", "observations"] = "state"
    actor_reg: float = hyperparameter(0.001, ge=0)
    gumbel_temperature: float = hyperparameter(1.0, gt=0)
    # the other agents' actions in agent i's actor loss: "buffer" (Lowe et al.) or "policy"
    # (the current policies' Gumbel-softmax samples, without gradient, as EPyMARL's learner)
    actor_others: Literal["buffer", "policy"] = "buffer"
    evaluation_greedy: bool = False  # evaluations sample the policy, as EPyMARL's MADDPG (True: its argmax)
    # exploring agents take a uniformly random action with this chance, annealed linearly over
    # epsilon_anneal_time steps (the paper's appendix D; EPyMARL's code has none: 0 and 0)
    epsilon_start: float = hyperparameter(1.0, ge=0, le=1)
    epsilon_finish: float = hyperparameter(0.05, ge=0, le=1)
    epsilon_anneal_time: int = hyperparameter(50_000, ge=0)


class MADDPG(StochasticPolicyMixin, OffPolicyAlgorithm):
    """MADDPG: MLP actors of 128 units, lr 7e-4, buffer 50000 episodes, batch 16, soft targets (tau 0.01)."""

    name = "maddpg"
    config_class = MADDPGConfig

    def _build(self) -> None:
        c, s = self.config, self.spaces
        N = self.n_agents
        self.policy = AgentNetwork(
            s.obs_dim, s.n_actions, N, c.hidden_dim, c.use_rnn, c.share_parameters, c.add_agent_id
        )
        seen = s.state_dim if c.critic_inputs == "state" else N * s.obs_dim
        in_dim = seen + N * s.n_actions + (N if c.share_parameters else 0)
        self.critic = CriticNetwork(in_dim, 1, N, c.hidden_dim, c.share_parameters)
        self.target_policy, self.target_critic = copy.deepcopy(self.policy), copy.deepcopy(self.critic)
        for module in self._modules().values():
            module.to(self.device)
        self.actor_optimizer = th.optim.Adam(self.policy.parameters(), lr=c.learning_rate)
        self.critic_optimizer = th.optim.Adam(self.critic.parameters(), lr=c.learning_rate)
        self.agent_ids = th.eye(N, device=self.device)
        self.buffer = self._make_buffer()
        self.target_cache = self._make_target_cache((N,))  # the target critics' values of the next step

    def _modules(self) -> dict[str, nn.Module]:
        return {
            "policy": self.policy,
            "critic": self.critic,
            "target_policy": self.target_policy,
            "target_critic": self.target_critic,
        }

    def _optimizers(self) -> dict[str, th.optim.Optimizer]:
        return {"actor": self.actor_optimizer, "critic": self.critic_optimizer}

    @property
    def exploration_epsilon(self) -> float:
        c = self.config
        return linear_epsilon(c.epsilon_start, c.epsilon_finish, c.epsilon_anneal_time, self.num_timesteps)

    def critic_features(self, states: th.Tensor, joint: th.Tensor) -> th.Tensor:
        """``states [B, T, S]`` and per-agent joint actions ``[B, T, N, N*A]`` -> ``[B, T, N, in_dim]``."""
        state = states.unsqueeze(-2).expand(*states.shape[:-1], self.n_agents, -1)
        x = th.cat([state, joint], dim=-1)
        return with_agent_ids(x, self.agent_ids) if self.config.share_parameters else x

    def _joint(self, onehot: th.Tensor) -> th.Tensor:
        """The same joint action ``[B, T, N, A]`` for every agent's critic: ``[B, T, N, N*A]``."""
        return onehot.flatten(-2).unsqueeze(-2).expand(*onehot.shape[:-2], self.n_agents, -1)

    def _next_q(self, obs: th.Tensor, states: th.Tensor, avail: th.Tensor) -> th.Tensor:
        """The target critics' values ``[B, T, N]`` of the target actors' greedy next actions."""
        next_logits = masked_logits(self.target_policy.forward_sequence(obs), avail)[:, 1:]
        next_actions = F.one_hot(next_logits.argmax(dim=-1), self.spaces.n_actions).float()
        return self.target_critic(self.critic_features(states[:, 1:], self._joint(next_actions))).squeeze(-1)

    def actor_loss(
        self, obs: th.Tensor, states: th.Tensor, avail: th.Tensor, onehot: th.Tensor, mask: th.Tensor
    ) -> th.Tensor:
        """Minus every agent's critic value of the joint action with its own action from its policy, plus ``actor_reg``.

        ``obs [B, T, N, O]``, ``states [B, T, S]``, ``avail [B, T, N, A]`` and the
        buffer's one-hot actions ``onehot [B, T, N, A]`` of the steps that have an action.
        """
        c, N = self.config, self.n_agents
        raw = self.policy.forward_sequence(obs)
        own = gumbel_softmax(masked_logits(raw, avail), c.gumbel_temperature, hard=True, generator=self.torch_rng)
        others = onehot if c.actor_others == "buffer" else own.detach()
        eye = th.eye(N, device=self.device).view(N, N, 1)  # row i: agent i's own action comes from its policy
        joint = (eye * own.unsqueeze(-3) + (1 - eye) * others.unsqueeze(-3)).flatten(-2)
        q_pi = self.critic(self.critic_features(states, joint)).squeeze(-1)
        available = avail.float()
        reg = ((raw**2) * available).sum() / available.sum()
        return -(q_pi * mask).sum() / mask.sum() + c.actor_reg * reg

    def train(self) -> float:
        c = self.config
        batch = self.buffer.sample(c.batch_size, self.rng)
        dev, N, A = self.device, self.n_agents, self.spaces.n_actions
        obs = th.as_tensor(batch.obs, device=dev)
        if c.critic_inputs == "observations":  # the original MADDPG's critic: every agent's observation
            states = obs.flatten(-2)
        else:
            states = th.as_tensor(batch.state, device=dev)
        avail = th.as_tensor(batch.avail, device=dev)
        actions = th.as_tensor(batch.actions, device=dev)
        rewards = self._reward(batch.reward, batch.filled)  # [B, T, N]
        terminated = th.as_tensor(batch.terminated, dtype=th.float32, device=dev).unsqueeze(-1)
        mask = th.as_tensor(batch.filled, dtype=th.float32, device=dev).unsqueeze(-1).expand(-1, -1, N)
        onehot = F.one_hot(actions, A).float()

        with th.no_grad():
            next_q = self._target_values(
                batch, obs.shape[1] - 1, lambda rows: self._next_q(obs[rows], states[rows], avail[rows])
            )
            targets = rewards + c.gamma * (1 - terminated) * next_q
        q = self.critic(self.critic_features(states[:, :-1], self._joint(onehot))).squeeze(-1)
        critic_loss = (((q - targets) * mask) ** 2).sum() / mask.sum()
        clip_and_step(self.critic_optimizer, critic_loss, c.grad_norm_clip)

        actor_loss = self.actor_loss(obs[:, :-1], states[:, :-1], avail[:, :-1], onehot, mask)
        clip_and_step(self.actor_optimizer, actor_loss, c.grad_norm_clip)

        self.n_updates += 1
        pairs = [(self.policy, self.target_policy), (self.critic, self.target_critic)]
        update_target(pairs, c.target_update_interval, self.n_updates)
        self.logger.record("train/critic_loss", float(critic_loss.detach()))
        return float(actor_loss.detach())

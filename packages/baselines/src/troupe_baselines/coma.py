"""COMA (Foerster et al. 2018): a centralised action-value critic and the counterfactual baseline.

For agent ``a`` the critic ``Q(s, o_a, u_{-a}, .)`` gives the value of each of
``a``'s actions with the others' actions fixed; the advantage is
``Q(s, u) - sum_u' pi_a(u') Q(s, (u_{-a}, u'))``.  The critic learns
TD(lambda) targets (``td_lambda`` 0.8, as the paper) from a target critic, or
n-step targets with ``td_lambda=None`` (EPyMARL's current config, ``q_nstep`` 10).
Episodes cut by the time limit bootstrap from the target critic at the final
state, with a joint action sampled from the policy there.
"""

from __future__ import annotations

import dataclasses

import torch as th
from torch import nn
from torch.nn import functional as F

from troupe_baselines.common.config import hyperparameter
from troupe_baselines.common.networks import CriticNetwork
from troupe_baselines.common.on_policy import OnPolicyAlgorithm, OnPolicyConfig
from troupe_baselines.common.records import Episodes
from troupe_baselines.common.utils import update_target


@dataclasses.dataclass
class COMAConfig(OnPolicyConfig):
    """COMA's hyperparameters: EPyMARL's (GRU actors of 64 units, lr 3e-4, hard target every 200 updates).

    The critic learns TD(lambda) targets with lambda 0.8, as the paper;
    ``td_lambda=None`` gives n-step targets (EPyMARL's current config, 10 steps).
    """

    learning_rate: float = 3e-4
    hidden_dim: int = 64
    target_update_interval: float = 200
    td_lambda: float | None = 0.8
    q_nstep: int = 10
    critic_hidden_dim: int = hyperparameter(128, ge=1)  # the critic's width (the actors' is hidden_dim)


def counterfactual_baseline(pi: th.Tensor, q: th.Tensor) -> th.Tensor:
    """``sum_u pi(u) Q(u)`` over the last axis: what agent ``a`` expects when the others' actions stay fixed."""
    return (pi * q).sum(dim=-1)


class COMA(OnPolicyAlgorithm):
    """COMA with EPyMARL's defaults: GRU actors of 64 units, lr 3e-4, 10 envs, hard target every 200 updates."""

    name = "coma"
    config_class = COMAConfig
    critic_sees = "state"

    def make_critic(self) -> nn.Module:
        """``Q(s, o_a, u_{-a}, .)``: one value per action of agent ``a``."""
        c, s = self.config, self.spaces
        in_dim = s.state_dim + s.obs_dim + self.n_agents * s.n_actions + (self.n_agents if c.share_parameters else 0)
        return CriticNetwork(in_dim, s.n_actions, self.n_agents, c.critic_hidden_dim, c.share_parameters)

    def coma_inputs(self, obs: th.Tensor, states: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Critic inputs ``[B, T, N, .]``: state, own observation, the other agents' one-hot actions, agent id."""
        N, A = self.n_agents, self.spaces.n_actions
        onehot = F.one_hot(actions, A).to(obs.dtype).flatten(-2)  # [B, T, N*A]
        others = 1 - th.eye(N, device=obs.device).repeat_interleave(A, dim=1)  # [N, N*A]: zero the agent's own
        joint = onehot.unsqueeze(-2) * others
        state = states.unsqueeze(-2).expand(*states.shape[:-1], N, -1)
        return self._with_id(th.cat([state, obs, joint], dim=-1))

    def train(self, episodes: Episodes) -> float:
        """One COMA update: the critic on TD(lambda) targets, the actors on the counterfactual advantage."""
        c = self.config
        b = self._tensors(episodes)
        rewards = self._reward(episodes.batch.reward, episodes.batch.filled)
        B = rewards.shape[0]
        logits = self._logits(b)  # [B, T+1, N, A]
        pi = F.softmax(logits, dim=-1)
        rows = th.arange(B, device=self.device)
        with th.no_grad():  # a joint action at the final state, for the bootstrap of cut-off episodes
            final_pi = pi[rows, b["lengths"]]
            final_pi = final_pi / final_pi.sum(-1, keepdim=True)
            final = th.multinomial(final_pi.reshape(-1, final_pi.shape[-1]), 1, True, generator=self.torch_rng)
            actions = th.cat([b["actions"], b["actions"].new_zeros(B, 1, self.n_agents)], dim=1)
            actions[rows, b["lengths"]] = final.view(final_pi.shape[:-1])
        inputs = self.coma_inputs(b["obs"], b["state"], actions)
        with th.no_grad():
            target_q = self.target_critic(inputs).gather(-1, actions.unsqueeze(-1)).squeeze(-1)
            targets = self._critic_targets(rewards, target_q, b)
        q = self.critic(inputs)[:, :-1]  # [B, T, N, A]
        taken = b["actions"].unsqueeze(-1)
        mask = b["mask"]
        _, critic_loss = self._fit_critic(targets, q.gather(-1, taken).squeeze(-1), mask)

        q = q.detach()
        advantages = q.gather(-1, taken).squeeze(-1) - counterfactual_baseline(pi[:, :-1].detach(), q)
        log_pi_taken, entropy = self._log_probs(logits[:, :-1], b["actions"])
        loss = -((advantages * log_pi_taken + c.entropy_coef * entropy) * mask).sum() / mask.sum()
        actor_loss = self._actor_step(loss, entropy, mask)

        self.n_updates += 1
        update_target([(self.critic, self.target_critic)], c.target_update_interval, self.n_updates)
        self.logger.record("train/critic_loss", critic_loss)
        return actor_loss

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

from typing import Any, ClassVar

import torch as th
from torch import nn
from torch.nn import functional as F

from troupe_baselines.common.base_class import Episodes
from troupe_baselines.common.networks import CriticNetwork
from troupe_baselines.common.on_policy import OnPolicyAlgorithm, masked_logits


def counterfactual_baseline(pi: th.Tensor, q: th.Tensor) -> th.Tensor:
    """``sum_u pi(u) Q(u)`` over the last axis: what agent ``a`` expects when the others' actions stay fixed."""
    return (pi * q).sum(dim=-1)


class COMA(OnPolicyAlgorithm):
    """COMA with EPyMARL's defaults: GRU actors of 64 units, lr 3e-4, 10 envs, hard target every 200 updates."""

    name = "coma"
    requires_common_reward = True
    defaults: ClassVar[dict[str, Any]] = {
        "learning_rate": 3e-4,
        "hidden_dim": 64,
        "target_update_interval": 200,
        "td_lambda": 0.8,
        "q_nstep": 10,
    }

    def make_critic(self) -> nn.Module:
        c = self.config
        return CriticNetwork(self.critic_input_dim(), self.spaces.n_actions, self.n_agents, 128, c.share_parameters)

    def critic_input_dim(self) -> int:
        s = self.spaces
        return (
            s.state_dim
            + s.obs_dim
            + self.n_agents * s.n_actions
            + (self.n_agents if self.config.share_parameters else 0)
        )

    def coma_inputs(self, obs: th.Tensor, states: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Critic inputs ``[B, T, N, .]``: state, own observation, the other agents' one-hot actions, agent id."""
        N, A = self.n_agents, self.spaces.n_actions
        onehot = F.one_hot(actions, A).to(obs.dtype).flatten(-2)  # [B, T, N*A]
        others = 1 - th.eye(N, device=obs.device).repeat_interleave(A, dim=1)  # [N, N*A]: zero the agent's own
        joint = onehot.unsqueeze(-2) * others
        state = states.unsqueeze(-2).expand(*states.shape[:-1], N, -1)
        return self._with_id(th.cat([state, obs, joint], dim=-1))

    def train(self, episodes: Episodes) -> float:
        c = self.config
        b = self._tensors(episodes)
        rewards = self._reward(episodes.batch.reward, episodes.batch.filled)
        B = rewards.shape[0]
        logits = masked_logits(self.policy.forward_sequence(b["obs"], b.get("hidden0")), b["avail"])  # [B, T+1, N, A]
        pi = F.softmax(logits, dim=-1)
        rows = th.arange(B, device=self.device)
        with th.no_grad():  # a joint action at the final state, for the bootstrap of cut-off episodes
            final = th.distributions.Categorical(probs=pi[rows, b["lengths"]]).sample()
            actions = th.cat([b["actions"], b["actions"].new_zeros(B, 1, self.n_agents)], dim=1)
            actions[rows, b["lengths"]] = final
        inputs = self.coma_inputs(b["obs"], b["state"], actions)
        with th.no_grad():
            target_q = self.target_critic(inputs).gather(-1, actions.unsqueeze(-1)).squeeze(-1)
            targets = self._critic_targets(rewards, target_q, b)
        q = self.critic(inputs)[:, :-1]  # [B, T, N, A]
        taken = b["actions"].unsqueeze(-1)
        q_taken = q.gather(-1, taken).squeeze(-1)
        mask = b["mask"]
        critic_loss = (((targets - q_taken) * mask) ** 2).sum() / mask.sum()
        self._clip_and_step(self.critic_optimizer, critic_loss, c.grad_norm_clip)

        q = q.detach()
        advantages = q.gather(-1, taken).squeeze(-1) - counterfactual_baseline(pi[:, :-1].detach(), q)
        log_pi = F.log_softmax(logits[:, :-1], dim=-1)
        log_pi_taken = log_pi.gather(-1, taken).squeeze(-1)
        entropy = -(log_pi.exp() * log_pi).sum(dim=-1)
        actor_loss = -((advantages * log_pi_taken + c.entropy_coef * entropy) * mask).sum() / mask.sum()
        self._clip_and_step(self.actor_optimizer, actor_loss, c.grad_norm_clip)

        self.n_updates += 1
        self._update_target([(self.critic, self.target_critic)], c.target_update_interval, self.n_updates)
        self.logger.record("train/critic_loss", float(critic_loss.detach()))
        self.logger.record("train/entropy", float((entropy.detach() * mask).sum() / mask.sum()))
        return float(actor_loss.detach())

"""Critic targets over whole episodes: n-step returns and TD(lambda) returns.

Arrays are ``[batch, time, agent]``: ``rewards`` and ``terminated`` cover the
``T`` steps taken, ``values`` the ``T + 1`` observations (the last one of each
episode is the state after its final step).  An episode of length ``L`` that
*terminated* has no value after its end; one that was *truncated* (time limit)
bootstraps from ``values[L]``, so time-outs are not mistaken for terminal
states.  Steps past an episode's end hold zero rewards and are masked out by
the caller.
"""

from __future__ import annotations

import torch as th


def _final_values(values: th.Tensor, terminated: th.Tensor, lengths: th.Tensor) -> th.Tensor:
    """``values`` with the value after a terminal step set to zero."""
    values = values.clone()
    b = th.arange(values.shape[0], device=values.device)
    ended = terminated[b, (lengths - 1).clamp(min=0)].to(values.dtype)
    values[b, lengths] = values[b, lengths] * (1 - ended).unsqueeze(-1)
    return values


def nstep_returns(
    rewards: th.Tensor, values: th.Tensor, terminated: th.Tensor, lengths: th.Tensor, gamma: float, n: int
) -> th.Tensor:
    """``G_t = sum_{k<h} gamma^k r_{t+k} + gamma^h V(t+h)`` with ``h = min(n, L - t)``."""
    B, T, N = rewards.shape
    values = _final_values(values, terminated, lengths)
    padded = th.cat([rewards, rewards.new_zeros(B, n, N)], dim=1)
    out = th.zeros_like(rewards)
    for k in range(n):
        out += gamma**k * padded[:, k : k + T]
    t = th.arange(T, device=rewards.device).unsqueeze(0)
    j = th.minimum(t + n, lengths.unsqueeze(1))  # [B, T], where the bootstrap value sits
    discount = gamma ** (j - t).clamp(min=0).to(rewards.dtype)
    boot = values.gather(1, j.unsqueeze(-1).expand(B, T, N))
    return out + discount.unsqueeze(-1) * boot


def lambda_returns(
    rewards: th.Tensor, values: th.Tensor, terminated: th.Tensor, lengths: th.Tensor, gamma: float, td_lambda: float
) -> th.Tensor:
    """``G_t = r_t + gamma ((1 - lambda) V(t+1) + lambda G_{t+1})``, with ``G_L = V(L)``."""
    B, T, _ = rewards.shape
    values = _final_values(values, terminated, lengths)
    out = th.zeros_like(rewards)
    following = values[:, T]
    end = lengths.view(B, 1)
    for t in range(T - 1, -1, -1):
        following = th.where(end <= t + 1, values[:, t + 1], following)
        out[:, t] = rewards[:, t] + gamma * ((1 - td_lambda) * values[:, t + 1] + td_lambda * following)
        following = out[:, t]
    return out

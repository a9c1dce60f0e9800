"""Sampling helpers: masked logits, categorical actions under masks, the straight-through Gumbel-softmax."""

from __future__ import annotations

import numpy as np
import torch as th
from torch.nn import functional as F

MASKED_LOGIT = -1e10


def masked_logits(logits: th.Tensor, avail: th.Tensor) -> th.Tensor:
    """``logits`` with the unavailable actions' set to a large negative number (probability 0 after softmax)."""
    return logits.masked_fill(~avail, MASKED_LOGIT)


def categorical_actions(logits: np.ndarray, avail: np.ndarray, rng: np.random.Generator, sample: bool) -> np.ndarray:
    """A sample of ``softmax(logits)`` over the available actions (Gumbel-max), or its argmax; ``[..., A] -> [...]``."""
    logits = np.where(avail, logits, -np.inf)
    if not sample:
        return logits.argmax(axis=-1)
    return (logits + rng.gumbel(size=logits.shape)).argmax(axis=-1)


def with_random_actions(actions: np.ndarray, avail: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
    """``actions`` with each replaced, with probability ``epsilon``, by a uniformly random available action."""
    if epsilon <= 0:
        return actions
    explore = rng.random(actions.shape) < epsilon
    # a uniformly random available action: the argmax of random keys over the available ones
    keys = np.where(avail, rng.random(avail.shape), -1.0)
    return np.where(explore, keys.argmax(axis=-1), actions)


def linear_epsilon(start: float, finish: float, anneal_time: int, timesteps: int) -> float:
    """Epsilon annealed linearly from ``start`` to ``finish`` over ``anneal_time`` steps, then held."""
    frac = min(timesteps / max(anneal_time, 1), 1.0)
    return start + frac * (finish - start)


def gumbel_softmax(
    logits: th.Tensor,
    temperature: float = 1.0,
    hard: bool = True,
    noise: th.Tensor | None = None,
    generator: th.Generator | None = None,
) -> th.Tensor:
    """``softmax((logits + g) / temperature)`` with Gumbel noise ``g`` (drawn from ``generator`` unless given).

    With ``hard`` the forward value is the one-hot argmax and the gradient that of
    the soft sample (the straight-through estimator MADDPG uses for discrete actions).
    """
    if noise is None:
        uniform = th.rand(logits.shape, generator=generator, dtype=logits.dtype, device=logits.device)
        uniform.clamp_(1e-20, 1.0)
        noise = -th.log(-th.log(uniform))
    soft = F.softmax((logits + noise) / temperature, dim=-1)
    if not hard:
        return soft
    one_hot = F.one_hot(soft.argmax(dim=-1), logits.shape[-1]).to(soft.dtype)
    return one_hot - soft.detach() + soft

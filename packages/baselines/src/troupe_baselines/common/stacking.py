"""Seed-stacked networks: the networks of S independent runs as one, with parameters ``[S, ...]``.

A seed group (:mod:`troupe_baselines.seed_group`) trains S runs of one
algorithm in one process.  :func:`stack_modules` turns the S runs' networks
(same class, same sizes) into one network of the same class whose ``Linear``
and ``GRU`` layers hold all S parameter sets (:class:`SeedLinear`,
:class:`SeedGRU`); :func:`share_memory` then points each run's own network
at its slice, so that the run's ``predict``, ``evaluate``, ``save`` and
checkpoints see the group's current parameters without a copy.

**The seed-major batch.**  A stacked network takes the same tensors as the
single one, with the batch axis (the first) holding the S runs' rows one run
after the other, the same number for each: ``[S * B, ...]``.  Each stacked
layer reshapes its input to ``[S, B * ..., in]`` and applies run ``s``'s
weights to block ``s`` in one batched matrix product, so the code that uses a
network does not change; only what reduces over the batch (losses, gradient
norms, reward statistics) must reduce per run (:func:`seed_means`,
:func:`clip_and_step_seeds`).  The GRU's sequence input is time-major
(``[T, S * B, in]``, as ``nn.GRU``'s): there the runs are on the second axis.
"""

from __future__ import annotations

import copy

import numpy as np
import torch as th
from torch import nn


class SeedLinear(nn.Module):
    """``S`` ``nn.Linear`` layers: ``weight [S, out, in]``, ``bias [S, out]``; input ``[S * B, ..., in]``."""

    def __init__(self, layers: list[nn.Linear]) -> None:
        super().__init__()
        self.n_seeds, self.in_features, self.out_features = len(layers), layers[0].in_features, layers[0].out_features
        self.weight = nn.Parameter(th.stack([layer.weight.detach() for layer in layers]).clone())
        self.bias = nn.Parameter(th.stack([layer.bias.detach() for layer in layers]).clone())

    def forward(self, x: th.Tensor) -> th.Tensor:
        blocks = x.reshape(self.n_seeds, -1, x.shape[-1])
        out = th.baddbmm(self.bias.unsqueeze(1), blocks, self.weight.transpose(1, 2))
        return out.reshape(*x.shape[:-1], self.out_features)

    def extra_repr(self) -> str:
        return f"seeds={self.n_seeds}, in_features={self.in_features}, out_features={self.out_features}"


class SeedGRU(nn.Module):
    """``S`` one-layer ``nn.GRU``s (time-major, ``nn.GRU``'s call and parameter names, stacked ``[S, ...]``).

    The input projection runs over all steps in one product; the recurrence
    steps through time (``nn.GRU``'s fused kernel takes one weight set only).
    """

    def __init__(self, layers: list[nn.GRU]) -> None:
        super().__init__()
        first = layers[0]
        if first.num_layers != 1 or first.bidirectional or first.batch_first or not first.bias:
            raise ValueError("SeedGRU stacks one-layer, unidirectional, time-major GRUs with biases")
        self.n_seeds, self.input_size, self.hidden_size = len(layers), first.input_size, first.hidden_size
        for name in ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"):
            stacked = th.stack([getattr(layer, name).detach() for layer in layers]).clone()
            setattr(self, name, nn.Parameter(stacked))

    def forward(self, x: th.Tensor, h0: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        steps, rows, _ = x.shape
        S, H = self.n_seeds, self.hidden_size
        per = rows // S
        blocks = x.reshape(steps, S, per, -1).transpose(0, 1).reshape(S, steps * per, -1)
        gi = th.baddbmm(self.bias_ih_l0.unsqueeze(1), blocks, self.weight_ih_l0.transpose(1, 2))
        gi = gi.view(S, steps, per, 3 * H)
        h = x.new_zeros(S, per, H) if h0 is None else h0.reshape(S, per, H)
        w_hh, b_hh = self.weight_hh_l0.transpose(1, 2), self.bias_hh_l0.unsqueeze(1)
        outs = []
        for g in gi.unbind(1):  # (indexing gi[:, t] would make every step's gradient as big as all of gi)
            gh = th.baddbmm(b_hh, h, w_hh)
            rz = th.sigmoid(g[..., : 2 * H] + gh[..., : 2 * H])
            n = th.tanh(g[..., 2 * H :] + rz[..., :H] * gh[..., 2 * H :])
            h = n + rz[..., H:] * (h - n)
            outs.append(h)
        out = th.stack(outs, dim=1)  # [S, T, per, H]
        return out.transpose(0, 1).reshape(steps, rows, H), h.reshape(1, rows, H)

    def extra_repr(self) -> str:
        return f"seeds={self.n_seeds}, input_size={self.input_size}, hidden_size={self.hidden_size}"


_STACKED = {nn.Linear: SeedLinear, nn.GRU: SeedGRU}


def stack_modules(modules: list[nn.Module]) -> nn.Module:
    """One network holding the parameters of ``modules`` (S networks of one class and size), seed-major.

    The result is a copy of ``modules[0]`` with every ``Linear`` and ``GRU``
    replaced by its stacked form and ``n_seeds = S`` set on it and on every
    submodule (so a network can branch where a seed-major layout needs it).
    Parameters of any other kind of layer are refused: there is no stacked form for them.
    """
    first = modules[0]
    if any(type(m) is not type(first) for m in modules):
        raise TypeError("stack_modules needs networks of one class")
    kind = _STACKED.get(type(first))
    if kind is not None:
        return kind(modules)
    stacked = copy.deepcopy(first)
    _replace(stacked, modules)
    for module in stacked.modules():
        module.n_seeds = len(modules)
    return stacked


def _replace(target: nn.Module, sources: list[nn.Module]) -> None:
    for name, child in list(target.named_children()):
        parts = [getattr(source, name) for source in sources]
        kind = _STACKED.get(type(child))
        if kind is not None:
            setattr(target, name, kind(parts))
        else:
            _replace(child, parts)
    if any(True for _ in target.parameters(recurse=False)):
        raise TypeError(f"{type(target).__name__} has parameters of its own; no stacked form for it")


def share_memory(stacked: nn.Module, modules: list[nn.Module]) -> None:
    """Point every parameter of ``modules[s]`` at slice ``s`` of ``stacked``'s (no copy; writes show in both)."""
    targets = [dict(m.named_parameters()) for m in modules]
    for name, param in stacked.named_parameters():
        for s, own in enumerate(targets):
            own[name].data = param.data[s]


def share_optimizer_state(stacked: th.optim.Optimizer, optimizers: list[th.optim.Optimizer]) -> None:
    """Make each run's optimiser state slice ``s`` of the stacked optimiser's (so checkpoints carry it).

    Parameters correspond in order; a per-parameter state tensor of the stacked
    optimiser ``[S, ...]`` becomes run ``s``'s ``[...]`` view; scalars (Adam's
    ``step``) are shared.  Call it after the stacked optimiser's first step
    (optimisers create their state lazily) and after loading state into it.
    """
    stacked_params = [p for g in stacked.param_groups for p in g["params"]]
    for s, optimizer in enumerate(optimizers):
        own = [p for g in optimizer.param_groups for p in g["params"]]
        for param, mine in zip(stacked_params, own):
            state = stacked.state.get(param)
            if state:
                optimizer.state[mine] = {
                    k: (v[s] if th.is_tensor(v) and v.dim() > 0 and v.shape[0] == len(optimizers) else v)
                    for k, v in state.items()
                }


def stack_optimizer_state(stacked: th.optim.Optimizer, optimizers: list[th.optim.Optimizer]) -> None:
    """Load the runs' optimiser states (e.g. from their checkpoints) into the stacked optimiser."""
    stacked_params = [p for g in stacked.param_groups for p in g["params"]]
    owns = [[p for g in o.param_groups for p in g["params"]] for o in optimizers]
    for i, param in enumerate(stacked_params):
        states = [o.state.get(own[i]) for o, own in zip(optimizers, owns)]
        if not all(states):
            continue
        stacked.state[param] = {
            k: th.stack([st[k] for st in states]) if states[0][k].dim() > 0 else states[0][k].clone() for k in states[0]
        }


def seed_means(numerator: th.Tensor, denominator: th.Tensor, n_seeds: int) -> th.Tensor:
    """``numerator.sum() / denominator.sum()``, per run for a seed-major batch: a scalar, or ``[S]`` losses.

    With one run the arithmetic is the single run's own; with S the sums are
    over each run's rows, so each run's gradient is that of its own loss.
    """
    if n_seeds == 1:
        return numerator.sum() / denominator.sum()
    return numerator.reshape(n_seeds, -1).sum(1) / denominator.reshape(n_seeds, -1).sum(1)


def clip_and_step_seeds(optimizer: th.optim.Optimizer, losses: th.Tensor, max_norm: float) -> np.ndarray:
    """One step on the runs' losses ``[S]``, each run's gradient clipped to ``max_norm`` by its own norm.

    Each run's parameters get only its own loss's gradient (the stacks do not
    mix runs), and Adam's or RMSprop's update is elementwise, so this is S
    independent optimiser steps; ``clip_grad_norm_``'s formula per run.
    Returns the runs' gradient norms before clipping.
    """
    optimizer.zero_grad()
    params = [p for g in optimizer.param_groups for p in g["params"]]
    losses.sum().backward(inputs=params)
    S = losses.shape[0]
    grads = [p.grad for p in params if p.grad is not None]
    norms = th.stack([g.reshape(S, -1).pow(2).sum(1) for g in grads]).sum(0).sqrt()
    coef = th.clamp(max_norm / (norms + 1e-6), max=1.0)
    for g in grads:
        g.mul_(coef.view(S, *([1] * (g.dim() - 1))))
    optimizer.step()
    return norms.detach().cpu().numpy()

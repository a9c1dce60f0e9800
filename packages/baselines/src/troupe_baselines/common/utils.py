"""Small helpers of the training loop: an optimiser step, target updates, thread limits, array blobs."""

from __future__ import annotations

import io
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import torch as th
from threadpoolctl import threadpool_limits
from torch import nn

from troupe_baselines.common.stacking import clip_and_step_seeds


def clip_and_step(optimizer: th.optim.Optimizer, loss: th.Tensor, max_norm: float) -> float | np.ndarray:
    """One step of ``optimizer`` on ``loss`` with the gradient norm clipped to ``max_norm``; returns the norm.

    A seed group's losses ``[S]`` are clipped per run
    (:func:`~troupe_baselines.common.stacking.clip_and_step_seeds`): then the norms are ``[S]``.
    """
    if loss.dim() == 1:
        return clip_and_step_seeds(optimizer, loss, max_norm)
    optimizer.zero_grad()
    params = [p for g in optimizer.param_groups for p in g["params"]]
    loss.backward(inputs=params)  # no gradients for other networks the loss went through (MADDPG's critic)
    grad_norm = th.nn.utils.clip_grad_norm_(params, max_norm)
    optimizer.step()
    return float(grad_norm)


def logged_value(value: th.Tensor) -> float | np.ndarray:
    """A loss or statistic for the logger: a float, or a seed group's ``[S]`` values (one per run)."""
    value = value.detach()
    return float(value) if value.dim() == 0 else value.cpu().numpy()


def update_target(pairs: list[tuple[nn.Module, nn.Module]], interval: float, n_updates: int) -> None:
    """Hard copy every ``interval`` updates when ``interval > 1``, else Polyak averaging with ``tau = interval``."""
    if interval > 1:
        if n_updates % int(interval) == 0:
            for online, target in pairs:
                target.load_state_dict(online.state_dict())
        return
    with th.no_grad():
        for online, target in pairs:
            for p, tp in zip(online.parameters(), target.parameters()):
                tp.mul_(1 - interval).add_(interval * p)


@contextmanager
def limited_threads(n_threads: int) -> Iterator[None]:
    """Torch and numpy's BLAS on ``n_threads`` threads inside the block, as they were afterwards.

    The matrices of one collection step are small; a second thread gains
    nothing on them, and when the other core is busy (another run, the envs)
    waiting for it stalls every step by up to milliseconds: QMIX on LBF ran at
    153 steps/s with torch's default of a thread per core on a busy 2-core
    machine, 1,769 on one thread; IA2C on MPE 3x slower beside a second run.
    """
    before = th.get_num_threads()
    th.set_num_threads(n_threads)
    try:
        with threadpool_limits(limits=n_threads, user_api="blas"):
            yield
    finally:
        th.set_num_threads(before)


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """Arrays as an ``.npz`` blob (no pickle) for a checkpoint."""
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()

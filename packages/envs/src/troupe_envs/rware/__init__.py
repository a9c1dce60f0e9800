"""The multi-robot warehouse (Christianos et al.; Papoudakis et al., appendix A.4)."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from troupe_envs._utils.params import build_config
from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.env import RWAREEnv
from troupe_envs.rware.game import ACTION_NAMES, WarehouseGame
from troupe_envs.rware.layout import Layout

ALIASES = {"max_steps": "max_cycles"}


def parallel_env(render_mode: str | None = None, task_id: str | None = None, **params: Any) -> RWAREEnv:
    """A warehouse ``ParallelEnv``; ``params`` are the fields of :class:`RWAREConfig`."""
    config = build_config(RWAREConfig, params, ALIASES)
    return RWAREEnv(config, render_mode=render_mode, task_id=task_id)


def raw_env(render_mode: str | None = None, **params: Any):
    """The AEC version of :func:`parallel_env` (PettingZoo's conversion)."""
    return parallel_to_aec(parallel_env(render_mode=render_mode, **params))


env = raw_env

__all__ = ["ACTION_NAMES", "Layout", "RWAREConfig", "RWAREEnv", "WarehouseGame", "env", "parallel_env", "raw_env"]

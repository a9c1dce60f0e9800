"""Level-Based Foraging (Albrecht & Ramamoorthy; Papoudakis et al., appendix A.3)."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from troupe_envs._utils.params import build_config
from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.env import LBFEnv
from troupe_envs.lbf.game import ACTION_NAMES, ForagingGame

ALIASES = {"max_episode_steps": "max_cycles"}


def parallel_env(render_mode: str | None = None, task_id: str | None = None, **params: Any) -> LBFEnv:
    """An LBF ``ParallelEnv``; ``params`` are the fields of :class:`LBFConfig`."""
    config = build_config(LBFConfig, params, ALIASES)
    return LBFEnv(config, render_mode=render_mode, task_id=task_id)


def raw_env(render_mode: str | None = None, **params: Any):
    """The AEC version of :func:`parallel_env` (PettingZoo's conversion)."""
    return parallel_to_aec(parallel_env(render_mode=render_mode, **params))


env = raw_env

__all__ = ["ACTION_NAMES", "ForagingGame", "LBFConfig", "LBFEnv", "env", "parallel_env", "raw_env"]

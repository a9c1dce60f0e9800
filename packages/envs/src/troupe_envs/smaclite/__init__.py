"""SMAC-lite: SMAC's battles (Samvelyan et al.; Papoudakis et al., appendix A.2) without StarCraft II."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from troupe_envs._utils.params import build_config
from troupe_envs.smaclite.env import ACTION_NAMES, SMACliteConfig, SMACliteEnv
from troupe_envs.smaclite.maps import MapError, MapSpec, available_maps, load_map
from troupe_envs.smaclite.units import UNIT_TYPES, UnitType

ALIASES = {"max_episode_steps": "max_cycles", "time_limit": "max_cycles", "map": "map_name"}


def parallel_env(render_mode: str | None = None, task_id: str | None = None, **params: Any) -> SMACliteEnv:
    """A SMAC-lite ``ParallelEnv``; ``params`` are the fields of :class:`SMACliteConfig`."""
    config = build_config(SMACliteConfig, params, ALIASES)
    return SMACliteEnv(config, render_mode=render_mode, task_id=task_id)


def raw_env(render_mode: str | None = None, **params: Any):
    """The AEC version of :func:`parallel_env` (PettingZoo's conversion)."""
    return parallel_to_aec(parallel_env(render_mode=render_mode, **params))


env = raw_env

__all__ = [
    "ACTION_NAMES",
    "UNIT_TYPES",
    "MapError",
    "MapSpec",
    "SMACliteConfig",
    "SMACliteEnv",
    "UnitType",
    "available_maps",
    "env",
    "load_map",
    "parallel_env",
    "raw_env",
]

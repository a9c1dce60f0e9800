"""The multi-robot warehouse (Christianos et al.; Papoudakis et al., appendix A.4)."""

from __future__ import annotations

from troupe_envs._utils.family import Family
from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.env import RWAREEnv, RWAREVectorEnv
from troupe_envs.rware.game import ACTION_NAMES, WarehouseGame
from troupe_envs.rware.layout import Layout

FAMILY: Family[RWAREConfig, RWAREEnv] = Family(RWAREConfig, RWAREEnv, vector=RWAREVectorEnv)
parallel_env, raw_env, env, parameter_names = FAMILY.parallel_env, FAMILY.raw_env, FAMILY.env, FAMILY.parameter_names
vector_env = FAMILY.vector_env

__all__ = [
    "ACTION_NAMES",
    "FAMILY",
    "Layout",
    "RWAREConfig",
    "RWAREEnv",
    "RWAREVectorEnv",
    "WarehouseGame",
    "env",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

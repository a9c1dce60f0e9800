"""SMAC-lite: SMAC's battles (Samvelyan et al.; Papoudakis et al., appendix A.2) without StarCraft II."""

from __future__ import annotations

from troupe_envs._utils.family import Family
from troupe_envs.smaclite.config import SMACliteConfig
from troupe_envs.smaclite.env import SMACliteEnv, SMACliteVectorEnv
from troupe_envs.smaclite.game import ACTION_NAMES, SMACliteGame
from troupe_envs.smaclite.maps import MapError, MapSpec, available_maps, load_map
from troupe_envs.smaclite.units import UNIT_TYPES, UnitType

FAMILY: Family[SMACliteConfig, SMACliteEnv] = Family(
    SMACliteConfig, SMACliteEnv, aliases={"time_limit": "max_cycles", "map": "map_name"}, vector=SMACliteVectorEnv
)
parallel_env, raw_env, env, parameter_names = FAMILY.parallel_env, FAMILY.raw_env, FAMILY.env, FAMILY.parameter_names
vector_env = FAMILY.vector_env

__all__ = [
    "ACTION_NAMES",
    "FAMILY",
    "UNIT_TYPES",
    "MapError",
    "MapSpec",
    "SMACliteConfig",
    "SMACliteEnv",
    "SMACliteGame",
    "SMACliteVectorEnv",
    "UnitType",
    "available_maps",
    "env",
    "load_map",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

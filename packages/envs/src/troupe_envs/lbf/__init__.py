"""Level-Based Foraging (Albrecht & Ramamoorthy; Papoudakis et al., appendix A.3)."""

from __future__ import annotations

from troupe_envs._utils.family import Family
from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.env import LBFEnv, LBFVectorEnv
from troupe_envs.lbf.game import ACTION_NAMES, ForagingGame

FAMILY: Family[LBFConfig, LBFEnv] = Family(LBFConfig, LBFEnv, vector=LBFVectorEnv)
parallel_env, raw_env, env, parameter_names = FAMILY.parallel_env, FAMILY.raw_env, FAMILY.env, FAMILY.parameter_names
vector_env = FAMILY.vector_env

__all__ = [
    "ACTION_NAMES",
    "FAMILY",
    "ForagingGame",
    "LBFConfig",
    "LBFEnv",
    "LBFVectorEnv",
    "env",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

"""The repeated matrix games of the paper's later version (climbing; penalty with k = 0 ... -100)."""

from __future__ import annotations

from troupe_envs._utils.family import Family
from troupe_envs.matrix.config import MatrixConfig
from troupe_envs.matrix.env import MatrixEnv, MatrixVectorEnv
from troupe_envs.matrix.game import MatrixGame

FAMILY: Family[MatrixConfig, MatrixEnv] = Family(MatrixConfig, MatrixEnv, vector=MatrixVectorEnv)
parallel_env, raw_env, env, parameter_names = FAMILY.parallel_env, FAMILY.raw_env, FAMILY.env, FAMILY.parameter_names
vector_env = FAMILY.vector_env

__all__ = [
    "FAMILY",
    "MatrixConfig",
    "MatrixEnv",
    "MatrixGame",
    "MatrixVectorEnv",
    "env",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

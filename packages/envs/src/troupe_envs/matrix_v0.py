"""The repeated matrix games, version 0: ``parallel_env(...)``, ``env(...)`` (AEC), ``vector_env(num_envs, ...)``
and ``parameter_names()``."""

from troupe_envs.matrix import (
    MatrixConfig,
    MatrixEnv,
    MatrixVectorEnv,
    env,
    parallel_env,
    parameter_names,
    raw_env,
    vector_env,
)

__all__ = [
    "MatrixConfig",
    "MatrixEnv",
    "MatrixVectorEnv",
    "env",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

"""The multi-robot warehouse, version 0: ``parallel_env(...)``, ``env(...)`` (AEC), ``vector_env(num_envs, ...)``
and ``parameter_names()``."""

from troupe_envs.rware import (
    RWAREConfig,
    RWAREEnv,
    RWAREVectorEnv,
    env,
    parallel_env,
    parameter_names,
    raw_env,
    vector_env,
)

__all__ = [
    "RWAREConfig",
    "RWAREEnv",
    "RWAREVectorEnv",
    "env",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

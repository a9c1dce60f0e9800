"""SMAC-lite, version 0: ``parallel_env(map_name=...)``, ``env(...)`` (AEC), ``vector_env(num_envs, ...)`` and
``parameter_names()``."""

from troupe_envs.smaclite import (
    SMACliteConfig,
    SMACliteEnv,
    SMACliteVectorEnv,
    env,
    parallel_env,
    parameter_names,
    raw_env,
    vector_env,
)

__all__ = [
    "SMACliteConfig",
    "SMACliteEnv",
    "SMACliteVectorEnv",
    "env",
    "parallel_env",
    "parameter_names",
    "raw_env",
    "vector_env",
]

"""The multi-robot warehouse, version 0: ``parallel_env(...)`` and ``env(...)`` (AEC)."""

from troupe_envs.rware import RWAREConfig, RWAREEnv, env, parallel_env, raw_env

__all__ = ["RWAREConfig", "RWAREEnv", "env", "parallel_env", "raw_env"]

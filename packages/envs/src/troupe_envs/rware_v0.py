"""The multi-robot warehouse, version 0: ``parallel_env(...)``, ``env(...)`` (AEC) and ``parameter_names()``."""

from troupe_envs.rware import RWAREConfig, RWAREEnv, env, parallel_env, parameter_names, raw_env

__all__ = ["RWAREConfig", "RWAREEnv", "env", "parallel_env", "parameter_names", "raw_env"]

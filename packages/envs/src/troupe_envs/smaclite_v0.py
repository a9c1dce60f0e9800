"""SMAC-lite, version 0: ``parallel_env(map_name=...)``, ``env(...)`` (AEC) and ``parameter_names()``."""

from troupe_envs.smaclite import SMACliteConfig, SMACliteEnv, env, parallel_env, parameter_names, raw_env

__all__ = ["SMACliteConfig", "SMACliteEnv", "env", "parallel_env", "parameter_names", "raw_env"]

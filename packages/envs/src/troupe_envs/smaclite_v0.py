"""SMAC-lite, version 0: ``parallel_env(map_name=...)`` and ``env(...)`` (AEC)."""

from troupe_envs.smaclite import SMACliteConfig, SMACliteEnv, env, parallel_env, raw_env

__all__ = ["SMACliteConfig", "SMACliteEnv", "env", "parallel_env", "raw_env"]

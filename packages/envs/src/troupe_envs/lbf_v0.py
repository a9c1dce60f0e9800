"""Level-Based Foraging, version 0: ``parallel_env(...)`` and ``env(...)`` (AEC)."""

from troupe_envs.lbf import LBFConfig, LBFEnv, env, parallel_env, raw_env

__all__ = ["LBFConfig", "LBFEnv", "env", "parallel_env", "raw_env"]

"""Level-Based Foraging, version 0: ``parallel_env(...)``, ``env(...)`` (AEC) and ``parameter_names()``."""

from troupe_envs.lbf import LBFConfig, LBFEnv, env, parallel_env, parameter_names, raw_env

__all__ = ["LBFConfig", "LBFEnv", "env", "parallel_env", "parameter_names", "raw_env"]

"""Level-Based Foraging, version 0: ``parallel_env(...)``, ``env(...)`` (AEC), ``vector_env(num_envs, ...)``
and ``parameter_names()``."""

from troupe_envs.lbf import LBFConfig, LBFEnv, LBFVectorEnv, env, parallel_env, parameter_names, raw_env, vector_env

__all__ = ["LBFConfig", "LBFEnv", "LBFVectorEnv", "env", "parallel_env", "parameter_names", "raw_env", "vector_env"]

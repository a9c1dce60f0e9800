"""MPE predator prey, version 0: ``parallel_env(...)``, ``env(...)`` (AEC), ``vector_env(num_envs, ...)``
and ``parameter_names()``."""

from troupe_envs.mpe import FAMILIES

_family = FAMILIES["predator_prey"]
parallel_env, raw_env, env = _family.parallel_env, _family.raw_env, _family.env
parameter_names, vector_env = _family.parameter_names, _family.vector_env

__all__ = ["env", "parallel_env", "parameter_names", "raw_env", "vector_env"]

"""MPE adversary, version 0: ``parallel_env(...)`` and ``env(...)`` (AEC)."""

from functools import partial

from troupe_envs import mpe

parallel_env = partial(mpe.parallel_env, "adversary")
raw_env = partial(mpe.raw_env, "adversary")
env = raw_env

__all__ = ["env", "parallel_env", "raw_env"]

"""troupe-envs: the multi-agent tasks of Papoudakis et al. as PettingZoo environments.

>>> import troupe_envs
>>> env = troupe_envs.make("lbf/8x8-2p-3f-v0")
>>> obs, infos = env.reset(seed=0)
>>> vec = troupe_envs.make_vec("lbf/8x8-2p-3f-v0", num_envs=256, seed=0)
>>> obs, infos = vec.reset()  # obs: [256, 2, 15]
"""

from troupe_envs import (
    lbf_v0,
    matrix_v0,
    mpe_adversary_v0,
    mpe_predator_prey_v0,
    mpe_speaker_listener_v0,
    mpe_spread_v0,
    rware_v0,
    smaclite_v0,
)
from troupe_envs.lbf.tasks import register_lbf_tasks
from troupe_envs.matrix.tasks import register_matrix_tasks
from troupe_envs.mpe.tasks import register_mpe_tasks
from troupe_envs.registry import TaskSpec, UnknownTaskError, make, make_aec, make_vec, register, spec, tasks
from troupe_envs.rware.tasks import register_rware_tasks
from troupe_envs.smaclite.tasks import register_smaclite_tasks

__version__ = "0.1.0"

register_lbf_tasks()
register_matrix_tasks()
register_mpe_tasks()
register_rware_tasks()
register_smaclite_tasks()

__all__ = [
    "TaskSpec",
    "UnknownTaskError",
    "__version__",
    "lbf_v0",
    "make",
    "make_aec",
    "make_vec",
    "matrix_v0",
    "mpe_adversary_v0",
    "mpe_predator_prey_v0",
    "mpe_speaker_listener_v0",
    "mpe_spread_v0",
    "register",
    "rware_v0",
    "smaclite_v0",
    "spec",
    "tasks",
]

"""troupe-baselines: multi-agent RL algorithms with a Stable-Baselines3-style API, for any PettingZoo ParallelEnv.

>>> import troupe_envs
>>> from troupe_baselines import QMIX
>>> model = QMIX(troupe_envs.make("lbf/8x8-2p-3f-v0"), seed=0).learn(50_000)
"""

from troupe_baselines.central_v import CentralV
from troupe_baselines.coma import COMA
from troupe_baselines.common.array_adapter import ArrayEnvAdapter
from troupe_baselines.common.env_adapter import MultiAgentEnvAdapter, VectorAdapter
from troupe_baselines.common.save_util import ModelFileError
from troupe_baselines.ia2c import IA2C
from troupe_baselines.ippo import IPPO
from troupe_baselines.iql import IQL
from troupe_baselines.maddpg import MADDPG
from troupe_baselines.mappo import MAPPO
from troupe_baselines.qmix import QMIX
from troupe_baselines.seed_group import SeedGroup
from troupe_baselines.vdn import VDN
from troupe_baselines.version import __version__

ALGORITHMS = {
    "iql": IQL,
    "vdn": VDN,
    "qmix": QMIX,
    "ia2c": IA2C,
    "central_v": CentralV,
    "coma": COMA,
    "maddpg": MADDPG,
    "ippo": IPPO,
    "mappo": MAPPO,
}

__all__ = [
    "ALGORITHMS",
    "COMA",
    "IA2C",
    "IPPO",
    "IQL",
    "MADDPG",
    "MAPPO",
    "QMIX",
    "VDN",
    "ArrayEnvAdapter",
    "CentralV",
    "ModelFileError",
    "MultiAgentEnvAdapter",
    "SeedGroup",
    "VectorAdapter",
    "__version__",
]

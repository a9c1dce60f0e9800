"""troupe-baselines: multi-agent RL algorithms with a Stable-Baselines3-style API, for any PettingZoo ParallelEnv.

>>> import troupe_envs
>>> from troupe_baselines import QMIX
>>> model = QMIX(troupe_envs.make("lbf/8x8-2p-3f-v0"), seed=0).learn(50_000)
"""

__version__ = "0.1.0"

from troupe_baselines.common.env_adapter import MultiAgentEnvAdapter
from troupe_baselines.common.save_util import ModelFileError
from troupe_baselines.iql import IQL
from troupe_baselines.qmix import QMIX
from troupe_baselines.vdn import VDN

ALGORITHMS = {"iql": IQL, "vdn": VDN, "qmix": QMIX}

__all__ = ["ALGORITHMS", "IQL", "QMIX", "VDN", "ModelFileError", "MultiAgentEnvAdapter", "__version__"]

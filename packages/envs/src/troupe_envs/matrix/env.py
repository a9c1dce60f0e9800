"""The repeated matrix games (climbing, penalty) as a PettingZoo ``ParallelEnv``, and as a vector env.

| | |
|---|---|
| Import | `from troupe_envs import matrix_v0` or `troupe_envs.make("matrix/climbing-v0")` |
| Vector env | `troupe_envs.make_vec("matrix/penalty-100-v0", num_envs=256)` |
| Agents | `agent_0` (chooses the row), `agent_1` (the column) |
| Actions | `Discrete(3)` |
| Observations | `Box(0, 1, (2,))`, always zeros |
| State | `Box(0, 1, (4,))`, always zeros (the observations, concatenated) |
| Action mask | `infos[agent]["action_mask"]`, int8, all ones |

Both agents receive the payoff of their joint action each step; an episode
is truncated after ``max_cycles`` (25) steps.  See the package README for the
payoff tables and the returns of optimal and random play.
"""

from __future__ import annotations

from typing import Any, ClassVar

from troupe_envs._utils.batched import BatchedParallelEnv
from troupe_envs._utils.vector import TroupeVectorEnv
from troupe_envs.matrix.config import MatrixConfig
from troupe_envs.matrix.game import MatrixGame

METADATA = {"name": "matrix_v0", "render_modes": ["human", "rgb_array", "ansi"], "render_fps": 5}


class MatrixEnv(BatchedParallelEnv):
    """A repeated matrix game; build it with :func:`troupe_envs.matrix_v0.parallel_env`."""

    metadata: ClassVar[dict[str, Any]] = {**METADATA, "is_parallelizable": True}

    def __init__(self, config: MatrixConfig, render_mode: str | None = None, task_id: str | None = None) -> None:
        super().__init__(MatrixGame(config), render_mode, task_id)
        self.config = config

    def __repr__(self) -> str:
        return self._describe(self._changed(self.config))


class MatrixVectorEnv(TroupeVectorEnv):
    """``num_envs`` copies of a matrix game; build it with :func:`troupe_envs.make_vec`."""

    metadata: ClassVar[dict[str, Any]] = METADATA

    def __init__(
        self,
        config: MatrixConfig,
        num_envs: int,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
    ) -> None:
        game = MatrixGame(config, num_envs)
        super().__init__(game, render_mode=render_mode, task_id=task_id, seed=seed, config=config)

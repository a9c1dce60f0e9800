"""A particle scenario as a PettingZoo ``ParallelEnv``, and as a vector env of many copies.

| | |
|---|---|
| Import | `troupe_envs.make("mpe/spread-v0")`, or `from troupe_envs import mpe_spread_v0` |
| Vector env | `troupe_envs.make_vec("mpe/spread-v0", num_envs=4096)` |
| Actions | `Discrete(5)`: 0 none, 1 -x, 2 +x, 3 -y, 4 +y (speaker: `Discrete(3)`); `Box(0, 1)` if continuous |
| Observations | `Box(-inf, inf)` float32 vectors (layout in each scenario's docstring) |
| State | the learning agents' observations, concatenated |
| Episode | truncated after `max_cycles` (25) steps; never terminates |
| Rules | `rules="original"` (the original MPE's, which the paper played) or `"mpe2"` |

``opponent_policy={"adversary_0": fn}`` hands agents to fixed policies: each
``fn(observation) -> action`` is called inside ``step()`` with that agent's
observation, and the agent no longer appears in ``possible_agents`` (see
:class:`~troupe_envs.mpe.scenario.MPEConfig` for policies that act on a batch).

Both envs play the same :class:`~troupe_envs.mpe.game.ParticleGame`, the
single env with one copy.  The vector env presents agents whose spaces
differ (speaker-listener, predator-prey, adversary) padded to the largest:
observations ``[num_envs, n_agents, widest]`` with zeros after each agent's
own values, masks with 0 for actions an agent does not have, continuous
actions ``[num_envs, n_agents, 5]`` of which the speaker reads the first 3;
``agent_observation_spaces`` and ``agent_action_spaces`` hold each agent's own
spaces, and ``state()`` is unpadded, as the single env's.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.batched import BatchedParallelEnv
from troupe_envs._utils.params import Params
from troupe_envs._utils.vector import TroupeVectorEnv
from troupe_envs.mpe.game import ParticleGame
from troupe_envs.mpe.scenario import Scenario

METADATA = {"name": "mpe_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10}


class MPEEnv(BatchedParallelEnv):
    """A Multi-Agent Particle Environment scenario; build one with ``troupe_envs.make``."""

    metadata: ClassVar[dict[str, Any]] = {**METADATA, "is_parallelizable": True}

    def __init__(self, scenario: Scenario, render_mode: str | None = None, task_id: str | None = None) -> None:
        """Play ``scenario``; its ``config`` also holds the env's parameters (time limit, action kind, opponents)."""
        game = ParticleGame(scenario)
        super().__init__(game, render_mode, task_id)
        self.config = scenario.config
        self.metadata = {**self.metadata, "name": f"mpe_{scenario.name}_v0"}
        self.continuous_actions = self.config.continuous_actions
        #: every scenario agent's observation space, fixed-policy agents included
        self.all_observation_spaces: dict[str, spaces.Box] = game.all_observation_spaces
        self._opponents = game.opponents
        #: the one copy's world and scenario (views: ``world.pos`` etc. are the game's arrays), for tests and tools
        self.world, self.scenario = game.view(0)

    @property
    def _obs(self) -> list[np.ndarray]:
        """Every scenario agent's current observation, fixed-policy agents included, in scenario order."""
        game = self._game
        return [game.observations_of(j)[0] for j in range(self.scenario.n_agents)]

    def set_world_state(
        self,
        pos: np.ndarray,
        vel: np.ndarray | None = None,
        comm: np.ndarray | None = None,
        goal: int | None = None,
    ) -> None:
        """Put the world in a given state (for tests and hand-made scenarios).

        ``pos``/``vel`` are ``(n_entities, 2)`` (agents first, then landmarks),
        ``comm`` is ``(n_agents, dim_c)``; ``goal`` picks the goal landmark of
        scenarios that have one.  Observations follow.
        """
        self._require_started("set_world_state()")
        self._game.set_state(0, pos, vel, comm, goal)

    def __repr__(self) -> str:
        head = self.task_id or self.scenario.name
        extra = []
        if self.continuous_actions:
            extra.append("continuous_actions=True")
        if self.max_cycles != 25:
            extra.append(f"max_cycles={self.max_cycles}")
        if self._opponents:
            extra.append(f"opponents={[name for _, name, _ in self._opponents]}")
        return f"<MPEEnv {head}{': ' + ', '.join(extra) if extra else ''}>"


class MPEVectorEnv(TroupeVectorEnv):
    """``num_envs`` copies of an MPE task; build it with :func:`troupe_envs.make_vec`.

    ``config`` is what ``repr`` reports (the task's parameters; by default the scenario's).
    """

    metadata: ClassVar[dict[str, Any]] = METADATA

    def __init__(
        self,
        scenario: Scenario,
        num_envs: int,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
        config: Params | None = None,
    ) -> None:
        self.metadata = {**METADATA, "name": f"mpe_{scenario.name}_v0"}
        game = ParticleGame(scenario, num_envs)
        config = scenario.config if config is None else config
        super().__init__(game, render_mode=render_mode, task_id=task_id, seed=seed, config=config)

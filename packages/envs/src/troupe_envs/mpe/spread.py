"""Cooperative navigation (``simple_spread``): N agents cover N landmarks without colliding.

Observation of agent i: ``[vel_i, pos_i, landmark_l - pos_i (each l), pos_j - pos_i
(each other j), comm_j (each other j)]``, 18 values for N = 3 (comm is all zeros:
the agents are silent).  Reward, as the original: each agent's
``r_i = -sum_l min_a |a - l| - #{agents a (i itself included) overlapping i}``,
and with ``shared_reward`` (the original's ``collaborative`` world) every agent
receives ``sum_i r_i``.  mpe2's (``rules="mpe2"``, ``local_ratio=0.5``):
``r_i = 0.5 (-sum_l min_a |a - l|) - 0.5 #{other agents overlapping i}``, not shared.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from troupe_envs._utils.params import param
from troupe_envs.mpe.scenario import AgentSpec, LandmarkSpec, Layout, MPEConfig, Scenario
from troupe_envs.mpe.world import World, ordered_sum


@dataclass(frozen=True)
class SpreadConfig(MPEConfig):
    label = "mpe spread"
    n_agents: int = param(3, ge=1)
    #: every agent receives the sum of the agents' rewards; None: as the rules (original: yes, mpe2: no)
    shared_reward: bool | None = None


class Spread(Scenario):
    config_class = SpreadConfig
    name = "spread"
    dim_c = 2

    def __init__(self, config: SpreadConfig) -> None:
        super().__init__(config)
        n_agents = config.n_agents
        self.agents = tuple(AgentSpec(f"agent_{i}", size=0.15, collide=True) for i in range(n_agents))
        self.landmarks = tuple(LandmarkSpec(size=0.05) for _ in range(n_agents))
        self.shared_reward = self.original if config.shared_reward is None else config.shared_reward
        self._agents = slice(0, n_agents)
        self._landmarks = slice(n_agents, 2 * n_agents)
        self._touching = 2 * 0.15  # two agents overlap below this distance

    def reset(self, world: World, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        world.place(envs, [rng.uniform(-1.0, 1.0, (world.n_entities, 2)) for rng in rngs])

    def observation_indices(self, layout: Layout, goal: int) -> list[np.ndarray]:
        n = self.n_agents
        out = []
        for i in range(n):
            others = [j for j in range(n) if j != i]
            idx = layout.vel(i) + layout.pos(i) + layout.rels(i, self.landmark_ids) + layout.rels(i, others)
            for j in others:
                idx += layout.comm(j)
            out.append(np.array(idx))
        return out

    def rewards(self, world: World) -> np.ndarray:
        dist = world.dist
        cover = ordered_sum(dist[:, self._landmarks].min(axis=0))
        collisions = (dist[:, self._agents] < self._touching).sum(axis=1)
        if self.original:
            return -cover - collisions
        return -0.5 * cover - 0.5 * (collisions - 1)  # mpe2: half global, half local without itself

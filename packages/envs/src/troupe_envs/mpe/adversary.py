"""Physical deception (``simple_adversary``): good agents hide the goal from an adversary.

One adversary (``adversary_0``) and N good agents (``agent_*``); N landmarks,
one of them the goal.  Good agents observe ``[goal - pos, landmark_l - pos
(each), other - pos (each other agent)]`` (10 values for N = 2), the adversary
``[landmark_l - pos, other - pos]`` (8).  Rewards (the original's shaped ones):
good agents ``-min_good |good - goal| + |adversary - goal|``, the adversary
``-|adversary - goal|^2``, the squared distance (mpe2, ``rules="mpe2"``: ``-|adversary - goal|``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from troupe_envs._utils.params import param
from troupe_envs.mpe.scenario import AgentSpec, LandmarkSpec, Layout, MPEConfig, Scenario, place_with_goal
from troupe_envs.mpe.world import World

ADVERSARY_COLOR = (0.85, 0.35, 0.35)
GOOD_COLOR = (0.35, 0.35, 0.85)
GOAL_COLOR = (0.15, 0.65, 0.15)


@dataclass(frozen=True)
class AdversaryConfig(MPEConfig):
    label = "mpe adversary"
    n_good: int = param(2, ge=1)


class Adversary(Scenario):
    config_class = AdversaryConfig
    name = "adversary"
    dim_c = 2
    has_goal = True

    def __init__(self, config: AdversaryConfig) -> None:
        super().__init__(config)
        n_good = config.n_good
        good = [AgentSpec(f"agent_{i}", size=0.15, color=GOOD_COLOR) for i in range(n_good)]
        self.agents = (AgentSpec("adversary_0", size=0.15, color=ADVERSARY_COLOR), *good)
        self.landmarks = tuple(LandmarkSpec(size=0.08, color=(0.15, 0.15, 0.15)) for _ in range(n_good))
        self._good = slice(1, n_good + 1)

    def reset(self, world: World, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        place_with_goal(world, envs, rngs, len(self.landmarks))

    def observation_indices(self, layout: Layout, goal: int) -> list[np.ndarray]:
        goal = self.landmark_ids[goal]
        out = []
        for i in range(self.n_agents):
            others = [j for j in range(self.n_agents) if j != i]
            goal_part = [] if i == 0 else layout.rel(i, goal)
            idx = goal_part + layout.rels(i, self.landmark_ids) + layout.rels(i, others)
            out.append(np.array(idx))
        return out

    def rewards(self, world: World) -> np.ndarray:
        to_goal = world.dist[:, self.landmark_ids[0] + world.goal, world.copies]
        good = -to_goal[self._good].min(axis=0) + to_goal[0]
        rewards = np.repeat(good[None], self.n_agents, axis=0)
        rewards[0] = -(to_goal[0] ** 2) if self.original else -to_goal[0]
        return rewards

    def entity_colors(self, goal: int) -> list[tuple[float, float, float]]:
        colors = super().entity_colors(goal)
        colors[self.landmark_ids[goal]] = GOAL_COLOR
        return colors

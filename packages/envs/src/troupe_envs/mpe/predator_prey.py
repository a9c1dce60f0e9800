"""Predator-prey (``simple_tag``): slower predators chase a faster prey among obstacles.

Predators ``adversary_*`` (size 0.075, accel 3, max speed 1.0) and prey
``agent_*`` (size 0.05, accel 4, max speed 1.3); obstacles of size 0.2.
Observation: ``[vel, pos, obstacle - pos (each), other - pos (each other
agent), vel of each other prey]`` (16 values for a predator, 14 for the prey).
Rewards (the original's, unshaped): every predator gets +10 for each
(predator, prey) pair in contact; a prey gets -10 for each predator touching
it and a penalty for leaving the area, per axis ``0`` below 0.9, ``10(x - 0.9)``
below 1 and ``min(exp(2x - 2), 10)`` beyond.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from troupe_envs._utils.params import param
from troupe_envs.mpe.scenario import AgentSpec, LandmarkSpec, Layout, MPEConfig, Scenario
from troupe_envs.mpe.world import World

PREDATOR_COLOR = (0.85, 0.35, 0.35)
PREY_COLOR = (0.35, 0.85, 0.35)


def boundary_penalty(x: float | np.ndarray) -> float | np.ndarray:
    """The prey's penalty for straying along one axis, ``x = |position|`` (a float, or an array of them)."""
    x = np.asarray(x, dtype=np.float64)
    # exp is capped at exp(3) > 10 before the cap of 10, so that far-away prey do not overflow it
    beyond = np.minimum(np.exp(np.minimum(2.0 * x - 2.0, 3.0)), 10.0)
    penalty = np.where(x < 0.9, 0.0, np.where(x < 1.0, (x - 0.9) * 10.0, beyond))
    return float(penalty) if penalty.ndim == 0 else penalty


@dataclass(frozen=True)
class PredatorPreyConfig(MPEConfig):
    label = "mpe predator_prey"
    n_predators: int = param(3, ge=1)
    n_prey: int = param(1, ge=1)
    n_obstacles: int = param(2, ge=0)


class PredatorPrey(Scenario):
    config_class = PredatorPreyConfig
    name = "predator_prey"
    dim_c = 2

    def __init__(self, config: PredatorPreyConfig) -> None:
        super().__init__(config)
        n_predators, n_prey, n_obstacles = config.n_predators, config.n_prey, config.n_obstacles
        self.agents = tuple(
            AgentSpec(f"adversary_{i}", size=0.075, collide=True, accel=3.0, max_speed=1.0, color=PREDATOR_COLOR)
            for i in range(n_predators)
        ) + tuple(
            AgentSpec(f"agent_{i}", size=0.05, collide=True, accel=4.0, max_speed=1.3, color=PREY_COLOR)
            for i in range(n_prey)
        )
        self.landmarks = tuple(LandmarkSpec(size=0.2, collide=True) for _ in range(n_obstacles))
        self._predators = slice(0, n_predators)
        self._prey = slice(n_predators, n_predators + n_prey)
        self._prey_ids = list(range(n_predators, n_predators + n_prey))
        self._touching = 0.075 + 0.05

    def reset(self, world: World, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        n, obstacles = self.n_agents, len(self.landmarks)
        starts = [
            np.concatenate([rng.uniform(-1.0, 1.0, (n, 2)), rng.uniform(-0.9, 0.9, (obstacles, 2))]) for rng in rngs
        ]
        world.place(envs, starts)

    def observation_indices(self, layout: Layout, goal: int) -> list[np.ndarray]:
        out = []
        for i in range(self.n_agents):
            others = [j for j in range(self.n_agents) if j != i]
            idx = layout.vel(i) + layout.pos(i) + layout.rels(i, self.landmark_ids) + layout.rels(i, others)
            for j in others:
                if j in self._prey_ids:
                    idx += layout.vel(j)
            out.append(np.array(idx))
        return out

    def rewards(self, world: World) -> np.ndarray:
        contact = world.dist[self._predators, self._prey] < self._touching
        rewards = np.empty((self.n_agents, world.num_envs))
        rewards[self._predators] = 10.0 * contact.sum(axis=(0, 1))
        rewards[self._prey] = -10.0 * contact.sum(axis=0)
        penalty = boundary_penalty(np.abs(world.pos[self._prey]))
        rewards[self._prey] -= penalty[:, 0] + penalty[:, 1]
        return rewards + 0.0  # no negative zeros

"""What a particle scenario defines: its entities, observations and rewards.

Observations are gathered from one flat float32 feature vector per step,

    [vel (E x 2) | pos (E x 2) | rel (E x E x 2, rel[i, j] = pos[j] - pos[i]) | comm (N x dim_c) | colours (L x 3)]

with an index array per agent that a scenario builds from the named pieces
below at each reset, so building every observation costs one gather each.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from troupe_envs._utils.params import Params, param
from troupe_envs.mpe.world import World

Policy = Callable[[np.ndarray], Any]
#: ``"original"``: the original MPE's rules, which the paper played; ``"mpe2"``: mpe2's (PettingZoo's MPE)
Rules = Literal["original", "mpe2"]


@dataclass(frozen=True)
class MPEConfig(Params):
    """The parameters every scenario has; each scenario's config adds its own.

    ``opponent_policy`` hands agents to fixed policies ``fn(observation) -> action``.
    ``rules`` picks where the original MPE and mpe2 differ: the order of the
    physics update and some scenarios' rewards (the README lists each difference).
    """

    label: ClassVar[str] = "mpe"
    max_cycles: int = param(25, ge=1)
    continuous_actions: bool = False
    opponent_policy: Mapping[str, Policy] | None = None
    rules: Rules = "original"


@dataclass(frozen=True)
class AgentSpec:
    name: str
    size: float
    movable: bool = True
    utterances: int = 0  # > 0: the agent speaks (one of this many symbols) instead of moving
    collide: bool = False
    accel: float = 5.0  # the action's force gain ("sensitivity" in the original)
    max_speed: float | None = None
    color: tuple[float, float, float] = (0.35, 0.35, 0.85)


@dataclass(frozen=True)
class LandmarkSpec:
    size: float
    collide: bool = False
    color: tuple[float, float, float] = (0.25, 0.25, 0.25)


class Layout:
    """Index arithmetic over the flat feature vector."""

    def __init__(self, n_entities: int, n_agents: int, dim_c: int) -> None:
        self.e, self.n, self.dim_c = n_entities, n_agents, dim_c
        self._pos0 = 2 * n_entities
        self._rel0 = 4 * n_entities
        self._comm0 = self._rel0 + 2 * n_entities * n_entities
        self._colour0 = self._comm0 + n_agents * dim_c

    def vel(self, e: int) -> list[int]:
        return [2 * e, 2 * e + 1]

    def pos(self, e: int) -> list[int]:
        return [self._pos0 + 2 * e, self._pos0 + 2 * e + 1]

    def rel(self, i: int, j: int) -> list[int]:
        """``pos[j] - pos[i]``."""
        k = self._rel0 + 2 * (i * self.e + j)
        return [k, k + 1]

    def rels(self, i: int, js) -> list[int]:
        """``pos[j] - pos[i]`` for each ``j`` in ``js``, concatenated."""
        return [k for j in js for k in self.rel(i, j)]

    def comm(self, a: int) -> list[int]:
        k = self._comm0 + a * self.dim_c
        return list(range(k, k + self.dim_c))

    def colour(self, landmark: int) -> list[int]:
        k = self._colour0 + 3 * landmark
        return [k, k + 1, k + 2]


class Scenario:
    """Base class; subclasses fill in the specs and the three methods.

    A scenario is built from its ``config_class``, the checked parameters of
    the scenario and of the env that plays it.
    """

    config_class: ClassVar[type[MPEConfig]] = MPEConfig
    name: str
    agents: tuple[AgentSpec, ...]
    landmarks: tuple[LandmarkSpec, ...]
    dim_c: int = 2
    #: every agent receives the sum of all agents' rewards (the original's ``world.collaborative``)
    shared_reward: bool = False

    def __init__(self, config: MPEConfig) -> None:
        self.config = config
        #: the original MPE's rules (not mpe2's)
        self.original = config.rules == "original"

    def reset(self, rng: np.random.Generator, world: World) -> None:
        """Draw the episode's start (same draws, in the same order, as mpe2)."""
        raise NotImplementedError

    def observation_indices(self, layout: Layout) -> list[np.ndarray]:
        """Per agent, where its observation's values sit in the feature vector."""
        raise NotImplementedError

    def rewards(self, world: World) -> np.ndarray:
        """Per-agent rewards after a step (``world.dist`` holds the pairwise distances)."""
        raise NotImplementedError

    # helpers ---------------------------------------------------------------
    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @property
    def landmark_ids(self) -> range:
        """Entity indices of the landmarks (they follow the agents)."""
        return range(len(self.agents), len(self.agents) + len(self.landmarks))

    def entity_colors(self) -> list[tuple[float, float, float]]:
        return [a.color for a in self.agents] + [lm.color for lm in self.landmarks]

    def make_world(self) -> World:
        specs = list(self.agents) + list(self.landmarks)
        return World(
            sizes=[s.size for s in specs],
            movable=[isinstance(s, AgentSpec) and s.movable for s in specs],
            collide=[s.collide for s in specs],
            max_speed=[s.max_speed if isinstance(s, AgentSpec) else None for s in specs],
            n_agents=self.n_agents,
            dim_c=self.dim_c,
            position_first=not self.original,
        )

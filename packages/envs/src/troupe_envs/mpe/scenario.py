"""What a particle scenario defines: its entities, its start, its observations and its rewards.

A scenario's rules act on a :class:`~troupe_envs.mpe.world.World` of any
number of copies.  Observations are gathered from each copy's row of
features (the world's :class:`~troupe_envs.mpe.world.Layout`) by an index
array per agent, which a scenario builds from the named pieces of the layout
for each goal its copies may have, so building every observation of every
copy costs one gather.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from troupe_envs._utils.params import Params, param
from troupe_envs.mpe.world import Layout, World

Policy = Callable[[np.ndarray], Any]
#: ``"original"``: the original MPE's rules, which the paper played; ``"mpe2"``: mpe2's (PettingZoo's MPE)
Rules = Literal["original", "mpe2"]


@dataclass(frozen=True)
class MPEConfig(Params):
    """The parameters every scenario has; each scenario's config adds its own.

    ``opponent_policy`` hands agents to fixed policies ``fn(observation) -> action``;
    one with a ``batch`` method, ``fn.batch(observations [k, size]) -> actions
    [k]`` (``[k, n]`` for continuous actions), acts for every copy of a vector
    env in one call (the shipped pretrained opponents do), any other once per copy.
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


class Scenario:
    """Base class; subclasses fill in the specs and the three rules.

    A scenario is built from its ``config_class``, the checked parameters of
    the scenario and of the env that plays it.  Its rules act on every copy
    of a world at once: ``reset`` on the copies given, ``rewards`` on all.
    """

    config_class: ClassVar[type[MPEConfig]] = MPEConfig
    name: str
    agents: tuple[AgentSpec, ...]
    landmarks: tuple[LandmarkSpec, ...]
    dim_c: int = 2
    #: every agent receives the sum of all agents' rewards (the original's ``world.collaborative``)
    shared_reward: bool = False
    #: an episode has a goal landmark (``World.goal``), drawn at reset, which some agents observe
    has_goal: ClassVar[bool] = False

    def __init__(self, config: MPEConfig) -> None:
        self.config = config
        #: the original MPE's rules (not mpe2's)
        self.original = config.rules == "original"

    def reset(self, world: World, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Draw the start of copies ``envs`` (positions, goal), copy ``envs[k]`` from ``rngs[k]``, with the same
        draws in the same order as mpe2."""
        raise NotImplementedError

    def observation_indices(self, layout: Layout, goal: int) -> list[np.ndarray]:
        """Per agent, where its observation's values sit in a copy's features when the goal is landmark ``goal``."""
        raise NotImplementedError

    def rewards(self, world: World) -> np.ndarray:
        """Each agent's reward in every copy after a step, ``[n_agents, num_envs]`` (``world.dist`` holds the
        distances)."""
        raise NotImplementedError

    # helpers ---------------------------------------------------------------
    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @property
    def landmark_ids(self) -> range:
        """Entity indices of the landmarks (they follow the agents)."""
        return range(len(self.agents), len(self.agents) + len(self.landmarks))

    @property
    def goals(self) -> range:
        """The goals a copy may have (landmark indices; only 0 in scenarios without a goal)."""
        return range(len(self.landmarks) if self.has_goal else 1)

    def observation_sizes(self) -> list[int]:
        """Each agent's number of observed values."""
        layout = Layout(len(self.agents) + len(self.landmarks), self.n_agents, self.dim_c, len(self.landmarks))
        return [len(index) for index in self.observation_indices(layout, 0)]

    def entity_colors(self, goal: int) -> list[tuple[float, float, float]]:
        """The colour of each entity drawn in a copy whose goal is ``goal``."""
        return [a.color for a in self.agents] + [lm.color for lm in self.landmarks]

    def make_world(self, num_envs: int = 1) -> World:
        specs = list(self.agents) + list(self.landmarks)
        return World(
            sizes=[s.size for s in specs],
            movable=[isinstance(s, AgentSpec) and s.movable for s in specs],
            collide=[s.collide for s in specs],
            max_speed=[s.max_speed if isinstance(s, AgentSpec) else None for s in specs],
            n_agents=self.n_agents,
            dim_c=self.dim_c,
            colours=[lm.color for lm in self.landmarks],
            num_envs=num_envs,
            position_first=not self.original,
        )


def place_with_goal(world: World, envs: np.ndarray, rngs: Sequence[np.random.Generator], n_goals: int) -> None:
    """The start of scenarios with a goal landmark (speaker-listener, adversary): each copy draws its goal,
    then every entity's position uniformly in [-1, 1]^2, in mpe2's order."""
    goals, positions = [], []
    for rng in rngs:
        goals.append(rng.integers(n_goals))
        positions.append(rng.uniform(-1.0, 1.0, (world.n_entities, 2)))
    world.goal[envs] = goals
    world.place(envs, positions)

"""Cooperative communication (``simple_speaker_listener``).

A static speaker sees the colour of the goal landmark (3 values) and utters
one of 3 symbols; the listener sees ``[vel, landmark_l - pos (each of 3),
speaker's utterance (3)]`` (11 values) and moves.  Both receive
``-|listener - goal|^2``; with ``shared_reward`` (the original's
``collaborative`` world; mpe2 does not share) each receives the sum over both agents.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from troupe_envs.mpe.scenario import AgentSpec, LandmarkSpec, Layout, MPEConfig, Scenario, place_with_goal
from troupe_envs.mpe.world import World

LANDMARK_COLORS = ((0.65, 0.15, 0.15), (0.15, 0.65, 0.15), (0.15, 0.15, 0.65))


@dataclass(frozen=True)
class SpeakerListenerConfig(MPEConfig):
    label = "mpe speaker_listener"
    #: every agent receives the sum of the agents' rewards; None: as the rules (original: yes, mpe2: no)
    shared_reward: bool | None = None


class SpeakerListener(Scenario):
    config_class = SpeakerListenerConfig
    name = "speaker_listener"
    dim_c = 3
    has_goal = True

    def __init__(self, config: SpeakerListenerConfig) -> None:
        super().__init__(config)
        self.agents = (
            AgentSpec("speaker_0", size=0.075, movable=False, utterances=3, color=(0.25, 0.25, 0.25)),
            AgentSpec("listener_0", size=0.075, color=(0.25, 0.25, 0.25)),
        )
        self.landmarks = tuple(LandmarkSpec(size=0.04, color=c) for c in LANDMARK_COLORS)
        self.shared_reward = self.original if config.shared_reward is None else config.shared_reward

    def reset(self, world: World, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        place_with_goal(world, envs, rngs, len(self.landmarks))

    def observation_indices(self, layout: Layout, goal: int) -> list[np.ndarray]:
        speaker = layout.colour(goal)
        listener = layout.vel(1) + layout.rels(1, self.landmark_ids) + layout.comm(0)
        return [np.array(speaker), np.array(listener)]

    def rewards(self, world: World) -> np.ndarray:
        to_goal = world.delta[1][self.landmark_ids[0] + world.goal, :, world.copies]
        dx, dy = to_goal[:, 0], to_goal[:, 1]
        reward = -(dx * dx + dy * dy)
        return np.stack((reward, reward))

    def entity_colors(self, goal: int) -> list[tuple[float, float, float]]:
        colors = super().entity_colors(goal)
        colors[1] = tuple(min(c + 0.45, 1.0) for c in LANDMARK_COLORS[goal])  # the listener wears its goal's colour
        return colors

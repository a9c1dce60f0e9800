"""The rules of the repeated matrix games over a batch of copies.

Every step both agents choose one of three actions and both receive the
payoff of the joint action; nothing else changes, so the observation is a
constant (two zeros, the original ``matrixgames`` package's "nostate"
observation) and an episode is truncated after ``max_cycles`` steps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.batched import ALL, BatchedGame, Envs
from troupe_envs.matrix.config import MatrixConfig


class MatrixGame(BatchedGame):
    """``num_envs`` repeated games: ``step(actions)`` pays ``payoff[a0, a1]`` to both agents."""

    def __init__(self, config: MatrixConfig, num_envs: int = 1) -> None:
        super().__init__(num_envs)
        self.config = config
        self.payoff = config.payoff
        self.max_cycles = config.max_cycles
        self.agents = ("agent_0", "agent_1")
        self.observation_space = spaces.Box(0.0, 1.0, (2,), np.float32)
        self.action_space = spaces.Discrete(3)
        self.state_space = spaces.Box(0.0, 1.0, (4,), np.float32)  # the observations, concatenated
        #: each copy's last joint action (-1 before the first step)
        self.last_actions = np.full((num_envs, 2), -1, np.int64)

    def reset(self, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """A new episode; nothing is drawn, so the generators are left as they are."""
        self.steps[envs] = 0
        self.last_actions[envs] = -1

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.last_actions[:] = actions
        reward = self.payoff[actions[:, 0], actions[:, 1]]
        terminated = np.zeros(self.num_envs, bool)
        return np.repeat(reward[:, None], 2, axis=1), terminated, self.time_limit(terminated)

    def observations(self, envs: Envs = ALL) -> np.ndarray:
        return np.zeros((len(self.steps[envs]), 2, 2), np.float32)

    def action_masks(self, envs: Envs = ALL) -> np.ndarray:
        return np.ones((len(self.steps[envs]), 2, 3), np.int8)

    def states(self, envs: Envs = ALL) -> np.ndarray:
        return np.zeros((len(self.steps[envs]), 4), np.float32)

    def render_rgb(self, index: int) -> np.ndarray:
        from troupe_envs.matrix.rendering import render_rgb

        return render_rgb(self.payoff, self.last_actions[index])

    def render_ansi(self, index: int) -> str:
        from troupe_envs.matrix.rendering import render_ansi

        return render_ansi(self.payoff, self.last_actions[index], int(self.steps[index]), self.max_cycles)

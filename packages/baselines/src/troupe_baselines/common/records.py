"""The records that pass between the env runner, the algorithms and the model files."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from troupe_baselines.common.buffers import EpisodeBatch


@dataclasses.dataclass(frozen=True)
class Spaces:
    """What a model must know of its env (saved with it)."""

    agents: tuple[str, ...]
    obs_dim: int
    n_actions: int
    state_dim: int
    episode_limit: int
    agent_actions: tuple[int, ...] = ()  # each agent's own number of actions (the rest is padding)

    @classmethod
    def of(cls, env: Any) -> Spaces:
        """The spaces of a :class:`~troupe_baselines.common.env_adapter.VectorAdapter`."""
        return cls(
            tuple(env.agents), env.obs_dim, env.n_actions, env.state_dim, env.episode_limit, tuple(env.agent_actions)
        )


@dataclasses.dataclass
class Episodes:
    """What one collection played (one row per episode or piece), as arrays with ``T + 1`` observation steps.

    Whole episodes, or with piece collection (see :class:`EpisodeRunner`)
    pieces of episodes as well: then ``initial_hidden`` is the policy's state
    at each piece's start (recurrent policies), ``finished`` says which rows
    end their episode and ``earlier_returns`` what the episode returned before
    the row.
    """

    batch: EpisodeBatch
    lengths: np.ndarray  # [rows] steps of each row
    infos: list[dict]  # the last info of each episode (battle_won, ...)
    reward_scalarisation: str = "sum"
    finished: np.ndarray | None = None  # [E] bool; None: every row is a whole episode
    earlier_returns: np.ndarray | None = None  # [E] the team return each episode had before this piece
    initial_hidden: np.ndarray | None = None  # [E, N, H] the policy's hidden state at each row's start
    copies: np.ndarray | None = None  # [E] the env copy each row was played in

    @property
    def returns(self) -> np.ndarray:
        """Team return of each row: over time, the sum (or mean) of the agents' rewards."""
        per_step = self.batch.reward.mean(axis=2) if self.reward_scalarisation == "mean" else self.batch.reward.sum(2)
        return per_step.sum(axis=1)

    @property
    def episode_returns(self) -> np.ndarray:
        """Team returns of the episodes that ended in this collection, from their first step."""
        if self.finished is None:
            return self.returns
        return (self.earlier_returns + self.returns)[self.finished]

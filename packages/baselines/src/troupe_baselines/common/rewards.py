"""The rewards an algorithm trains on: the team's or each agent's own, standardised as configured."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd


def training_rewards(
    reward: np.ndarray,
    filled: np.ndarray,
    team_reward: bool,
    scalarisation: str,
    standardise: bool | str,
    running: RunningMeanStd,
) -> np.ndarray:
    """Rewards ``[B, T, N]`` for training from the agents' own rewards ``[B, T, N]``.

    With ``team_reward`` every agent gets the team reward: the sum of the
    agents' rewards, or their mean with ``scalarisation="mean"`` (for envs that
    give every agent the whole team reward, as SMAC-lite does).
    ``standardise=True`` divides by the ``running`` statistics (EPyMARL's, updated
    here with the filled steps); ``"batch"`` by the batch's own mean and standard
    deviation, as the paper's appendix B (``delta = 1e-10``).
    """
    if team_reward:
        team = reward.mean(axis=-1, keepdims=True) if scalarisation == "mean" else reward.sum(-1, keepdims=True)
        reward = np.repeat(team, reward.shape[-1], axis=-1)
    if standardise == "batch":
        values = reward[filled]
        reward = (reward - values.mean()) / (values.std() + 1e-10)
    elif standardise:
        running.update(reward[filled].reshape(-1))
        reward = (reward - running.mean) / np.sqrt(running.var + 1e-8)
    return reward

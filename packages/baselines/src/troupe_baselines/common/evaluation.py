"""Evaluation episodes and their summary (SB3's ``evaluate_policy``, for teams)."""

from __future__ import annotations

from typing import Any

import numpy as np

from troupe_baselines.common.runner import EpisodeRunner, PolicyStep


def evaluate_episodes(
    runner: EpisodeRunner, policy_step: PolicyStep, n_episodes: int, seed: int | None = None
) -> dict[str, Any]:
    """``n_episodes`` episodes acting in ``"evaluate"`` mode: the team returns, their mean and std, the win rate.

    ``seed`` reseeds the envs for the first episodes; the envs' own random
    streams go on after that.  The win rate is there when the env reports
    ``battle_won`` (SMAC-lite).
    """
    returns: list[float] = []
    wins: list[bool] = []
    while len(returns) < n_episodes:
        episodes = runner.run(policy_step, "evaluate", seed=seed)
        seed = None
        returns.extend(episodes.returns.tolist())
        wins.extend(info["battle_won"] for info in episodes.infos if "battle_won" in info)
    returns = returns[:n_episodes]
    out: dict[str, Any] = {
        "mean_return": float(np.mean(returns)),
        "std_return": float(np.std(returns)),
        "returns": returns,
    }
    if wins:
        out["win_rate"] = float(np.mean(wins[:n_episodes]))
    return out

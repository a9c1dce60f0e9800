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
    streams go on after that.  With ``E`` env copies, copy ``e`` plays
    ``n_episodes // E`` episodes (one more for the first ``n_episodes % E``),
    its first ones, so that short episodes, which end first, are not
    favoured; they are listed round-robin over the copies.  The win rate is
    there when the env reports ``battle_won`` (SMAC-lite).
    """
    E = runner.env.n_envs
    quota = [n_episodes // E + (e < n_episodes % E) for e in range(E)]
    played: list[list[tuple[float, dict]]] = [[] for _ in range(E)]
    while any(len(p) < q for p, q in zip(played, quota)):
        episodes = runner.run(policy_step, "evaluate", seed=seed)
        seed = None
        copies = episodes.copies if episodes.copies is not None else np.arange(len(episodes.lengths))
        for e, ret, info in zip(copies.tolist(), episodes.returns.tolist(), episodes.infos):
            played[e].append((ret, info))
    runner.end_episodes()
    chosen = [played[e][k] for k in range(max(quota)) for e in range(E) if k < quota[e]]
    returns = [ret for ret, _ in chosen]
    wins = [info["battle_won"] for _, info in chosen if "battle_won" in info]
    out: dict[str, Any] = {
        "mean_return": float(np.mean(returns)),
        "std_return": float(np.std(returns)),
        "returns": returns,
    }
    if wins:
        out["win_rate"] = float(np.mean(wins))
    return out

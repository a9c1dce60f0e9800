"""Measuring a fixed opponent: scripted teams and the team's return over seeded episodes.

How the README's table of opponent strengths is made (``tools/measure_mpe_opponents.py``)
and what ``tests/test_mpe_opponents.py`` replays at a smaller episode count.  A team is
a dict from each learning agent to a policy ``fn(observation) -> action``, or to
``None`` for uniformly random actions.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

Policy = Callable[[np.ndarray], int]


def toward(offset: np.ndarray, stop: float = 0.0) -> int:
    """The discrete move along the larger axis of ``offset`` (no-op within ``stop`` of the target)."""
    dx, dy = float(offset[0]), float(offset[1])
    if dx * dx + dy * dy <= stop * stop:
        return 0
    if abs(dx) >= abs(dy):
        return 2 if dx > 0 else 1  # +x, -x
    return 4 if dy > 0 else 3  # +y, -y


def chaser(n_predators: int = 3, n_obstacles: int = 2) -> Policy:
    """A predator that moves straight at the (first) prey, read from its observation."""
    at = 4 + 2 * n_obstacles + 2 * (n_predators - 1)  # [vel, pos, obstacles, other predators, prey, ...]

    def policy(obs: np.ndarray) -> int:
        return toward(obs[at : at + 2])

    return policy


def landmark_guard(index: int, n_landmarks: int = 2) -> Policy:
    """A good agent of adversary: agent 0 goes to the goal, agent ``k`` to the ``k``-th other landmark.

    Its observation is ``[goal - pos, landmark_l - pos (each), ...]``; the goal is the landmark
    whose offset equals the goal's.
    """

    def policy(obs: np.ndarray) -> int:
        goal = obs[0:2]
        landmarks = obs[2 : 2 + 2 * n_landmarks].reshape(n_landmarks, 2)
        if index == 0:
            return toward(goal, stop=0.05)
        others = np.argsort(np.abs(landmarks - goal).sum(axis=1))[1:]
        return toward(landmarks[others[(index - 1) % len(others)]], stop=0.05)

    return policy


def team_returns(env, team: Mapping[str, Policy | None], episodes: int, seed: int = 0) -> np.ndarray:
    """Per episode, the sum over ``env.possible_agents`` of their returns; episode ``k`` is seeded ``seed + k``.

    ``env`` plays the opponent itself (a ``-pt`` task, or ``opponent_policy``);
    random team members draw from ``numpy.random.default_rng(seed + k)``.
    """
    missing = set(env.possible_agents) - set(team)
    if missing:
        raise ValueError(f"team has no policy for {sorted(missing)}")
    out = np.zeros(episodes)
    for k in range(episodes):
        rng = np.random.default_rng(seed + k)
        obs, _ = env.reset(seed=seed + k)
        while env.agents:
            actions = {
                a: int(rng.integers(env.action_space(a).n)) if team[a] is None else team[a](obs[a]) for a in env.agents
            }
            obs, rewards, *_ = env.step(actions)
            out[k] += sum(rewards.values())
    return out

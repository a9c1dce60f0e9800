"""One env's PettingZoo observation dict as the batch arrays a policy acts on (what ``predict`` takes)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from troupe_baselines.common.records import Spaces


def pack_observations(
    spaces: Spaces, observation: Mapping[str, Any], action_masks: Mapping[str, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``obs [1, N, obs_dim]`` and ``avail [1, N, n_actions]`` for the agents of ``spaces``.

    Observations are flattened and zero-padded as the env adapter does; a dict
    observation's ``"action_mask"`` is its mask unless ``action_masks`` gives
    one; padded actions are never available; an agent missing from
    ``observation`` (it left the episode) may only take action 0.
    """
    n = len(spaces.agents)
    obs = np.zeros((1, n, spaces.obs_dim), np.float32)
    avail = np.zeros((1, n, spaces.n_actions), bool)
    for i, count in enumerate(spaces.agent_actions or [spaces.n_actions] * n):
        avail[0, i, :count] = True
    for i, agent in enumerate(spaces.agents):
        if agent not in observation:
            avail[0, i] = False
            avail[0, i, 0] = True
            continue
        value = observation[agent]
        mask = None
        if isinstance(value, Mapping):
            mask, value = value.get("action_mask"), value["observation"]
        if action_masks is not None and agent in action_masks:
            mask = action_masks[agent]
        flat = np.asarray(value, dtype=np.float32).reshape(-1)
        if flat.size > spaces.obs_dim:
            raise ValueError(
                f"observation of {agent!r} has {flat.size} values; the model was trained on {spaces.obs_dim}"
            )
        obs[0, i, : flat.size] = flat
        if mask is not None:
            m = np.asarray(mask, dtype=bool).reshape(-1)
            avail[0, i] = False
            avail[0, i, : m.size] = m
            if not m.any():
                raise ValueError(f"the action mask of {agent!r} allows no action")
    return obs, avail

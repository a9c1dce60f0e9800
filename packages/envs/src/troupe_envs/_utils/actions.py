"""Checking a joint action dict against the agents and their discrete spaces."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np


def _as_index(value: Any) -> int | None:
    """The int an action stands for, or None when it is not an integer scalar."""
    if type(value) is int:
        return value
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)) and np.issubdtype(value.dtype, np.integer):
        return int(value.reshape(()))
    return None


def discrete_actions(actions: Mapping[str, Any], agents: Sequence[str], n_actions: int) -> list[int]:
    """Return the actions of ``agents`` in order as ints, or raise ``ValueError``.

    Every live agent must have exactly one action, an integer in
    ``0..n_actions-1``; keys that are not live agents are errors too.
    """
    try:
        out = [actions[agent] for agent in agents]
    except (KeyError, TypeError):
        out = []
    if len(out) == len(actions) and all(type(a) is int and 0 <= a < n_actions for a in out):
        return out  # the common case: plain ints for exactly the live agents
    if not isinstance(actions, Mapping):
        raise ValueError(f"actions must be a dict from agent id to action, got {type(actions).__name__}")
    out = []
    for agent in agents:
        try:
            value = actions[agent]
        except KeyError:
            raise ValueError(
                f"no action for agent {agent!r}; step() needs one action for each of {list(agents)}"
            ) from None
        index = _as_index(value)
        if index is None or not 0 <= index < n_actions:
            raise ValueError(
                f"action {value!r} for agent {agent!r} is not in Discrete({n_actions}): "
                f"give an int in 0..{n_actions - 1}"
            )
        out.append(index)
    if len(actions) != len(out):
        extra = [k for k in actions if k not in set(agents)]
        raise ValueError(f"actions given for unknown or finished agents {extra}; live agents are {list(agents)}")
    return out

"""Checking actions: a joint action dict against the live agents and their spaces (every single env's
``step``), and an action array against the copies and agents of a vector env."""

from __future__ import annotations

import reprlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces


class ActionChecker:
    """Checks actions against the agents' action spaces: :meth:`joint` a step's dict, :meth:`one` one action.

    Discrete actions come back as ints, ``MultiDiscrete`` ones as int arrays and
    ``Box`` ones as float64 arrays.  Plain ints for agents that all have the
    same ``Discrete`` space take a fast path that builds nothing but the
    returned list.
    """

    def __init__(self, action_spaces: Mapping[str, spaces.Space]) -> None:
        self._checks: dict[str, Callable[[str, Any], Any]] = {}
        for agent, space in action_spaces.items():
            if isinstance(space, spaces.Discrete):
                check = _DiscreteCheck(space).check
            elif isinstance(space, spaces.MultiDiscrete):
                check = _MultiDiscreteCheck(space).check
            elif isinstance(space, spaces.Box):
                check = _BoxCheck(space).check
            else:
                raise TypeError(f"ActionChecker cannot check {space} (agent {agent!r})")
            self._checks[agent] = check
        # the number of actions of every agent, for the fast path; 0 unless all spaces are one Discrete(n)
        sizes = {int(s.n) if isinstance(s, spaces.Discrete) else 0 for s in action_spaces.values()}
        self._n = sizes.pop() if len(sizes) == 1 else 0

    def joint(self, actions: Mapping[str, Any], agents: Sequence[str]) -> list[Any]:
        """The actions of ``agents``, in that order, from a step's ``actions`` dict.

        ``actions`` must hold exactly one action for each live agent in
        ``agents`` (and nothing else), each inside the agent's space; anything
        else raises ``ValueError`` naming the agents or the action and what is
        allowed.
        """
        if type(actions) is not dict and not isinstance(actions, Mapping):
            raise ValueError(
                f"actions must be a dict from agent id to action, got {type(actions).__name__}; "
                f"give one action for each live agent in env.agents ({list(agents)})"
            )
        try:
            values = [actions[agent] for agent in agents]
        except KeyError:
            values = None
        if values is None or len(actions) != len(agents):
            raise _wrong_agents(actions, agents)
        n = self._n
        if n:  # the common case, plain ints in range, costs one loop (faster than all())
            for value in values:
                if type(value) is not int or not 0 <= value < n:
                    break
            else:
                return values
        checks = self._checks
        return [checks[agent](agent, value) for agent, value in zip(agents, values)]

    def one(self, agent: str, value: Any) -> Any:
        """One agent's action, checked against its space (``ValueError`` if it is outside)."""
        return self._checks[agent](agent, value)


def _wrong_agents(actions: Mapping[str, Any], agents: Sequence[str]) -> ValueError:
    live = set(agents)
    missing = [agent for agent in agents if agent not in actions]
    extra = [key for key in actions if key not in live]
    problems = []
    if missing:
        problems.append(f"no action for agent{'s' * (len(missing) > 1)} {', '.join(map(repr, missing))}")
    if extra:
        problems.append(f"actions given for unknown or finished agents {extra}")
    return ValueError(
        f"{'; '.join(problems)}: every live agent in env.agents needs exactly one action; env.agents is {list(agents)}"
    )


_SHORT = reprlib.Repr()
_SHORT.maxother = 80  # a small array's repr in full, a large one's cut


def _rejected(agent: str, value: Any, space: str, wanted: str) -> ValueError:
    return ValueError(f"action {_SHORT.repr(value)} for agent {agent!r} is not in {space}: give {wanted}")


def _as_array(value: Any, kinds: str) -> np.ndarray | None:
    """``value`` as an array whose dtype kind is one of ``kinds``, or None (strings, objects, ragged lists)."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        return None
    return array if array.dtype.kind in kinds else None


class _DiscreteCheck:
    """Discrete(n): a Python or numpy int (not a bool), or an int array of one element."""

    def __init__(self, space: spaces.Discrete) -> None:
        if int(space.start) != 0:
            raise TypeError(f"ActionChecker checks Discrete spaces that start at 0, not {space}")
        self.n = int(space.n)

    def check(self, agent: str, value: Any) -> int:
        if type(value) is int or isinstance(value, np.integer):
            index = int(value)
        elif isinstance(value, np.ndarray) and value.dtype.kind in "iu" and value.size == 1 and value.ndim <= 1:
            index = int(value.reshape(()))
        else:
            index = -1
        if not 0 <= index < self.n:
            raise _rejected(agent, value, f"Discrete({self.n})", f"an int in 0..{self.n - 1}")
        return index


class _MultiDiscreteCheck:
    """MultiDiscrete(nvec) of one dimension: a sequence or array of ints with entry i in 0..nvec[i]-1."""

    def __init__(self, space: spaces.MultiDiscrete) -> None:
        self.nvec = np.asarray(space.nvec)
        if self.nvec.ndim != 1:
            raise TypeError(f"ActionChecker checks one-dimensional MultiDiscrete spaces, not {space}")
        self.name = f"MultiDiscrete([{', '.join(map(str, self.nvec.tolist()))}])"
        ranges = ", ".join(f"0..{n - 1}" for n in self.nvec.tolist())
        self.wanted = f"{len(self.nvec)} ints, in {ranges}"

    def check(self, agent: str, value: Any) -> np.ndarray:
        array = _as_array(value, "iu")
        if array is None or array.shape != self.nvec.shape or not ((array >= 0) & (array < self.nvec)).all():
            raise _rejected(agent, value, self.name, self.wanted)
        return array


class _BoxCheck:
    """One-dimensional Box of one low and one high bound: an array or sequence of numbers inside it."""

    def __init__(self, space: spaces.Box) -> None:
        low, high = np.unique(space.low), np.unique(space.high)
        if len(space.shape) != 1 or len(low) != 1 or len(high) != 1:
            raise TypeError(f"ActionChecker checks one-dimensional Box spaces with one low and one high, not {space}")
        self.low, self.high, self.shape, self.name = float(low[0]), float(high[0]), space.shape, str(space)
        self.wanted = f"{space.shape[0]} finite floats in [{self.low:g}, {self.high:g}] (an array or a list)"

    def check(self, agent: str, value: Any) -> np.ndarray:
        array = _as_array(value, "iuf")
        if array is not None and array.shape == self.shape:
            array = array.astype(np.float64, copy=False)
            # min/max are NaN when any entry is, and NaN fails both comparisons
            if self.low <= array.min() and array.max() <= self.high:
                return array
        raise _rejected(agent, value, self.name, self.wanted)


class BatchActionChecker:
    """Checks a vector env's actions: an int array ``[num_envs, n_agents]``, agent ``j``'s in ``Discrete(n[j])``;
    for agents that all have one ``Box``, a float array ``[num_envs, n_agents, *box.shape]`` inside it; for
    agents that all have one ``MultiDiscrete(nvec)``, an int array ``[num_envs, n_agents, len(nvec)]``.

    A bad array raises ``ValueError`` saying what shape and values are
    wanted; a value outside its agent's space names the copy and the agent.
    """

    def __init__(self, action_spaces: Mapping[str, spaces.Space], num_envs: int) -> None:
        self.agents = list(action_spaces)
        first = next(iter(action_spaces.values()))
        self._box: _BoxCheck | None = None
        self._nvec: np.ndarray | None = None
        if isinstance(first, spaces.MultiDiscrete):
            if any(space != first for space in action_spaces.values()) or first.nvec.ndim != 1:
                raise TypeError(
                    f"BatchActionChecker checks agents that share one 1-D MultiDiscrete, not {action_spaces}"
                )
            self._nvec = first.nvec.astype(np.int64)
            self.sizes = self._nvec
            self.shape = (num_envs, len(self.agents), len(self._nvec))
            return
        if isinstance(first, spaces.Box):
            if any(space != first for space in action_spaces.values()):
                raise TypeError(f"BatchActionChecker checks agents that all have one Box space, not {action_spaces}")
            self._box = _BoxCheck(first)
            self.shape: tuple[int, ...] = (num_envs, len(self.agents), *self._box.shape)
            return
        for agent, space in action_spaces.items():
            if not isinstance(space, spaces.Discrete) or int(space.start) != 0:
                raise TypeError(f"BatchActionChecker checks Discrete spaces that start at 0, not {space} ({agent!r})")
        self.sizes = np.array([int(s.n) for s in action_spaces.values()], dtype=np.int64)
        self.shape = (num_envs, len(self.agents))

    def __call__(self, actions: Any) -> np.ndarray:
        """``actions`` as an int64 array (float64 for a Box; a view where possible), after checking it."""
        if self._box is not None:
            return self._floats(actions)
        array = _as_array(actions, "biufcUSO")
        if array is None or array.dtype.kind not in "iu":
            got = f"{array.dtype} values" if array is not None else f"a {type(actions).__name__} that is no array"
            raise ValueError(f"actions must be ints, one per agent of each copy (shape {self.shape}); got {got}")
        parts = "" if self._nvec is None else f", {len(self._nvec)}"
        if array.shape != self.shape:
            each = "one int" if self._nvec is None else f"{len(self._nvec)} ints"
            raise ValueError(
                f"actions must have shape (num_envs, n_agents{parts}) = {self.shape}, {each} per agent of each "
                f"copy; got shape {array.shape}"
            )
        bad = (array < 0) | (array >= self.sizes)
        if bad.any():
            env, j = (int(i) for i in np.argwhere(bad)[0][:2])
            if self._nvec is not None:
                space = f"MultiDiscrete([{', '.join(map(str, self._nvec.tolist()))}])"
                raise ValueError(
                    f"action {array[env, j].tolist()} for agent {self.agents[j]!r} in env {env} is not in {space}: "
                    f"give entry i in 0..nvec[i] - 1"
                )
            n = int(self.sizes[j])
            raise ValueError(
                f"action {array[env, j]} for agent {self.agents[j]!r} in env {env} is not in Discrete({n}): "
                f"give an int in 0..{n - 1}"
            )
        return array.astype(np.int64, copy=False)

    def _floats(self, actions: Any) -> np.ndarray:
        box = self._box
        wanted = f"{box.shape[0]} finite floats in [{box.low:g}, {box.high:g}]"
        array = _as_array(actions, "biufcUSO")
        if array is None or array.dtype.kind not in "iuf":
            got = f"{array.dtype} values" if array is not None else f"a {type(actions).__name__} that is no array"
            raise ValueError(f"actions must be numbers, {wanted} per agent of each copy; got {got}")
        if array.shape != self.shape:
            raise ValueError(
                f"actions must have shape (num_envs, n_agents, {', '.join(map(str, box.shape))}) = {self.shape}, "
                f"{wanted} per agent of each copy; got shape {array.shape}"
            )
        array = array.astype(np.float64, copy=False)
        # min/max are NaN when any entry is, and NaN fails both comparisons
        if not (box.low <= array.min() and array.max() <= box.high):
            env, j = (int(i) for i in np.argwhere(~((array >= box.low) & (array <= box.high)))[0][:2])
            raise ValueError(
                f"action {_SHORT.repr(array[env, j])} for agent {self.agents[j]!r} in env {env} is not in "
                f"{box.name}: give {wanted}"
            )
        return array

"""The task registry: ``make(task_id, **overrides)``, ``make_vec(task_id, num_envs)``, ``tasks()``, ``register()``.

Every task is also registered in PettingZoo's own registry under the same id,
so ``pettingzoo.make("parallel", "lbf/8x8-2p-3f-v0")`` works after
``import troupe_envs``.
"""

from __future__ import annotations

import difflib
import functools
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from pettingzoo import AECEnv, ParallelEnv

from troupe_envs._utils.family import Family, to_aec
from troupe_envs._utils.vector import TroupeVectorEnv


class UnknownTaskError(KeyError):
    """Raised by :func:`make` for an id that is not registered."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class TaskSpec:
    """A registered task: an entry point (a family's, or any callable) and the parameters that define it."""

    id: str
    entry_point: Callable[..., ParallelEnv]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    tags: tuple[str, ...] = ()
    description: str = ""

    @property
    def family(self) -> str:
        return self.id.split("/", 1)[0]

    @property
    def in_paper(self) -> bool:
        """One of the 17 tasks of the paper (tag ``"paper"``)."""
        return "paper" in self.tags

    def make(self, render_mode: str | None = None, **overrides: Any) -> ParallelEnv:
        """The task's env; ``overrides`` replace its parameters, under any of the family's names for them."""
        if isinstance(self.entry_point, Family):
            overrides = self.entry_point.canonical(overrides)
        params = {**self.kwargs, **overrides}
        return self.entry_point(render_mode=render_mode, task_id=self.id, **params)

    @property
    def vectorised(self) -> bool:
        """Whether :func:`make_vec` builds this task (its family's rules run over a batch of copies)."""
        return isinstance(self.entry_point, Family) and self.entry_point.vector is not None

    def make_vec(self, num_envs: int, seed: int | None = None, render_mode: str | None = None, **overrides: Any):
        """``num_envs`` copies of the task as one vector env (see :func:`make_vec`)."""
        if not self.vectorised:
            families = sorted({t.family for t in _REGISTRY.values() if t.vectorised})
            example = next(t.id for t in _REGISTRY.values() if t.vectorised)
            raise NotImplementedError(
                f"make_vec: {self.id!r} has no vector env: the {self.family} family is not vectorised yet. "
                f"Vectorised families: {', '.join(families)} (e.g. make_vec({example!r}, num_envs=16)); "
                f"make({self.id!r}) builds the single env."
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise TypeError(f"make_vec: num_envs must be an int >= 1, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"make_vec: num_envs must be an int >= 1, got {num_envs}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise TypeError(f"make_vec: seed must be an int or None, got {seed!r}")
        family: Family = self.entry_point  # type: ignore[assignment]
        params = {**self.kwargs, **family.canonical(overrides)}
        return family.vector_env(
            int(num_envs), render_mode=render_mode, task_id=self.id, seed=None if seed is None else int(seed), **params
        )


_REGISTRY: dict[str, TaskSpec] = {}
_VARIANTS: dict[str, str] = {}  # family -> how its generated ("variant") ids are made
_ID = re.compile(r"^[a-z0-9_]+/[\w.-]+-v\d+$")


def register(
    task_id: str,
    entry_point: Callable[..., ParallelEnv],
    kwargs: Mapping[str, Any] | None = None,
    *,
    tags: tuple[str, ...] = (),
    description: str = "",
) -> TaskSpec:
    """Register ``task_id`` (``family/name-vN``); ``entry_point(**kwargs)`` builds it.

    Tags in use: ``"paper"`` (the paper's 17 tasks), ``"paper-later"`` (the
    task list of its later version) and ``"variant"`` (other parameter sets).
    """
    if not _ID.match(task_id):
        raise ValueError(f"task id {task_id!r} must look like 'family/name-v0'")
    if task_id in _REGISTRY:
        raise ValueError(f"task {task_id!r} is already registered")
    spec = TaskSpec(task_id, entry_point, MappingProxyType(dict(kwargs or {})), tuple(tags), description)
    _REGISTRY[task_id] = spec
    _register_with_pettingzoo(task_id)
    return spec


def describe_variants(family: str, pattern: str) -> None:
    """Say how ``family``'s generated tasks (tag ``"variant"``) are named.

    An unknown id of that family then lists the family's other tasks and
    ``pattern`` instead of every variant.
    """
    _VARIANTS[family] = pattern


def spec(task_id: str) -> TaskSpec:
    """The :class:`TaskSpec` of ``task_id``; an unknown id raises :class:`UnknownTaskError` saying what is near."""
    try:
        return _REGISTRY[task_id]
    except KeyError:
        raise UnknownTaskError(_unknown(task_id)) from None


def _unknown(task_id: str) -> str:
    """The message for an unknown id: the close matches, and the tasks of the family it names (or the families)."""
    close = difflib.get_close_matches(task_id, list(_REGISTRY), n=3)
    hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
    head = f"unknown task {task_id!r}.{hint}"
    family = task_id.split("/", 1)[0] if "/" in task_id else None
    families = sorted({t.family for t in _REGISTRY.values()})
    if family not in families:
        where = f"There is no family {family!r}:" if family else "Ids look like 'family/name-v0';"
        return f"{head} {where} the families are {', '.join(families)} (troupe_envs.tasks(family) lists one's tasks)."
    ids = tasks(family)
    pattern = _VARIANTS.get(family)
    if pattern is None:
        return f"{head} The {family} tasks: {', '.join(ids)}."
    named = [t for t in ids if "variant" not in _REGISTRY[t].tags]
    return (
        f"{head} The {family} tasks: {', '.join(named)}, and {len(ids) - len(named)} variants named {pattern}; "
        f"troupe_envs.tasks({family!r}) lists all {len(ids)}."
    )


def make(task_id: str, render_mode: str | None = None, **overrides: Any) -> ParallelEnv:
    """Build the registered task ``task_id`` as a PettingZoo ``ParallelEnv``.

    ``overrides`` replace the task's parameters, e.g.
    ``make("lbf/8x8-2p-3f-v0", sight=2, max_cycles=100)``.
    """
    return spec(task_id).make(render_mode=render_mode, **overrides)


def make_vec(
    task_id: str, num_envs: int, *, seed: int | None = None, render_mode: str | None = None, **overrides: Any
) -> TroupeVectorEnv:
    """``num_envs`` copies of the registered task ``task_id`` stepped together, as arrays.

    Observations ``[num_envs, n_agents, ...]``, actions ``[num_envs, n_agents]``,
    auto-reset in Gymnasium's "same-step" mode (see :class:`~troupe_envs._utils.vector.TroupeVectorEnv`).
    With ``seed``, copy ``i`` plays the episodes of the single env reset with
    ``seed + i``.  ``overrides`` replace the task's parameters, as in :func:`make`.
    A family that is not vectorised yet raises ``NotImplementedError`` naming those that are.
    """
    return spec(task_id).make_vec(num_envs, seed=seed, render_mode=render_mode, **overrides)


def make_aec(task_id: str, render_mode: str | None = None, **overrides: Any) -> AECEnv:
    """Like :func:`make`, as an AEC env (PettingZoo's parallel-to-AEC conversion, as every family's ``env()``)."""
    return to_aec(make(task_id, render_mode=render_mode, **overrides))


def tasks(family: str | None = None, *, tag: str | None = None, paper_only: bool = False) -> list[str]:
    """Registered task ids, optionally of one family (``"lbf"``), with a tag, or only the paper's 17."""
    if paper_only:
        tag = "paper"
    return [
        t.id for t in _REGISTRY.values() if (family is None or t.family == family) and (tag is None or tag in t.tags)
    ]


def _register_with_pettingzoo(task_id: str) -> None:
    import pettingzoo

    pz_register = getattr(pettingzoo, "register", None)
    if pz_register is None:  # pettingzoo < 1.27 has no registry
        return
    pz_register("parallel", task_id, functools.partial(make, task_id))
    pz_register("aec", task_id, functools.partial(make_aec, task_id))

"""The task registry: ``make(task_id, **overrides)``, ``tasks()``, ``register()``.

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

from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec


class UnknownTaskError(KeyError):
    """Raised by :func:`make` for an id that is not registered."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class TaskSpec:
    """A registered task: an entry point and the parameters that define it."""

    id: str
    entry_point: Callable[..., ParallelEnv]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    in_paper: bool = False
    description: str = ""

    @property
    def family(self) -> str:
        return self.id.split("/", 1)[0]

    def make(self, render_mode: str | None = None, **overrides: Any) -> ParallelEnv:
        params = {**self.kwargs, **overrides}
        return self.entry_point(render_mode=render_mode, task_id=self.id, **params)


_REGISTRY: dict[str, TaskSpec] = {}
_ID = re.compile(r"^[a-z0-9_]+/[\w.-]+-v\d+$")


def register(
    task_id: str,
    entry_point: Callable[..., ParallelEnv],
    kwargs: Mapping[str, Any] | None = None,
    *,
    in_paper: bool = False,
    description: str = "",
) -> TaskSpec:
    """Register ``task_id`` (``family/name-vN``); ``entry_point(**kwargs)`` builds it."""
    if not _ID.match(task_id):
        raise ValueError(f"task id {task_id!r} must look like 'family/name-v0'")
    if task_id in _REGISTRY:
        raise ValueError(f"task {task_id!r} is already registered")
    spec = TaskSpec(task_id, entry_point, MappingProxyType(dict(kwargs or {})), in_paper, description)
    _REGISTRY[task_id] = spec
    _register_with_pettingzoo(task_id)
    return spec


def spec(task_id: str) -> TaskSpec:
    """The :class:`TaskSpec` of ``task_id``; unknown ids list what exists."""
    try:
        return _REGISTRY[task_id]
    except KeyError:
        close = difflib.get_close_matches(task_id, list(_REGISTRY), n=3)
        hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
        raise UnknownTaskError(
            f"unknown task {task_id!r}.{hint} Registered tasks: {', '.join(sorted(_REGISTRY))}"
        ) from None


def make(task_id: str, render_mode: str | None = None, **overrides: Any) -> ParallelEnv:
    """Build the registered task ``task_id`` as a PettingZoo ``ParallelEnv``.

    ``overrides`` replace the task's parameters, e.g.
    ``make("lbf/8x8-2p-3f-v0", sight=2, max_cycles=100)``.
    """
    return spec(task_id).make(render_mode=render_mode, **overrides)


def make_aec(task_id: str, render_mode: str | None = None, **overrides: Any) -> AECEnv:
    """Like :func:`make`, as an AEC env (PettingZoo's parallel-to-AEC conversion)."""
    return parallel_to_aec(make(task_id, render_mode=render_mode, **overrides))


def tasks(family: str | None = None, *, paper_only: bool = False) -> list[str]:
    """Registered task ids, optionally of one family (``"lbf"``) or only the paper's."""
    return [
        t.id for t in _REGISTRY.values() if (family is None or t.family == family) and (not paper_only or t.in_paper)
    ]


def _register_with_pettingzoo(task_id: str) -> None:
    import pettingzoo

    pz_register = getattr(pettingzoo, "register", None)
    if pz_register is None:  # pettingzoo < 1.27 has no registry
        return
    pz_register("parallel", task_id, functools.partial(make, task_id))
    pz_register("aec", task_id, functools.partial(make_aec, task_id))

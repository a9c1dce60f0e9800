"""A family's PettingZoo constructors, made in one place from its config class and how it builds its env.

Every family (and every MPE scenario) is a :class:`Family`; its package
exports the family's bound methods as PettingZoo's module-level constructors::

    FAMILY = Family(LBFConfig, LBFEnv)
    parallel_env, raw_env, env, parameter_names = FAMILY.parallel_env, FAMILY.raw_env, FAMILY.env, ...

A family is also the entry point of its registered tasks: calling it builds
the ``ParallelEnv``, and :meth:`TaskSpec.make <troupe_envs.registry.TaskSpec.make>`
reads its :meth:`~Family.canonical` names, so that an override under another
name (``max_episode_steps=100``) replaces the task's own value.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Generic, TypeVar

from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from troupe_envs._utils.params import Params, build_config

C = TypeVar("C", bound=Params)
E = TypeVar("E", bound=ParallelEnv)

#: the original packages' names for the time limit, accepted by every family
TIME_LIMIT_ALIASES = {"max_episode_steps": "max_cycles", "max_steps": "max_cycles"}


def to_aec(env: ParallelEnv) -> AECEnv:
    """The AEC version of a ``ParallelEnv``: PettingZoo's conversion, order-enforcing wrapper included.

    No out-of-bounds wrapper is added: the envs check every action themselves
    and explain a bad one in a ``ValueError``.
    """
    return parallel_to_aec(env)


class Family(Generic[C, E]):
    """The constructors of one env family.

    ``build(config, render_mode=..., task_id=...)`` makes the env from a
    checked config (the env class itself, for most families).  ``aliases``
    maps other names of parameters (the original packages') to ours, on top
    of :data:`TIME_LIMIT_ALIASES`.  ``vector(config, num_envs, render_mode=...,
    task_id=..., seed=...)`` makes the family's vector env, for the families
    whose rules run over a batch of copies (None for the others).
    """

    def __init__(
        self,
        config_class: type[C],
        build: Callable[..., E],
        aliases: Mapping[str, str] | None = None,
        vector: Callable[..., Any] | None = None,
    ) -> None:
        self.config_class = config_class
        self.build = build
        self.aliases = {**TIME_LIMIT_ALIASES, **(aliases or {})}
        self.vector = vector

    def parallel_env(self, render_mode: str | None = None, task_id: str | None = None, **params: Any) -> E:
        """A ``ParallelEnv`` of this family; ``params`` are the fields of its config (:meth:`parameter_names`)."""
        return self.build(self.config(params), render_mode=render_mode, task_id=task_id)

    def raw_env(self, render_mode: str | None = None, **params: Any) -> AECEnv:
        """The AEC version of :meth:`parallel_env` (:func:`to_aec`)."""
        return to_aec(self.parallel_env(render_mode=render_mode, **params))

    #: PettingZoo's ``env()``: the AEC env, which the conversion already wraps
    env = raw_env

    def vector_env(
        self,
        num_envs: int,
        render_mode: str | None = None,
        task_id: str | None = None,
        seed: int | None = None,
        **params: Any,
    ) -> Any:
        """``num_envs`` copies as one vector env (:func:`troupe_envs.make_vec`); ``NotImplementedError`` if the
        family has none."""
        if self.vector is None:
            raise NotImplementedError(f"the {self.config_class.label} family has no vector env")
        return self.vector(self.config(params), num_envs, render_mode=render_mode, task_id=task_id, seed=seed)

    __call__ = parallel_env

    def parameter_names(self) -> tuple[str, ...]:
        """The parameters ``parallel_env`` takes (aliases aside)."""
        return self.config_class.parameter_names()

    def config(self, params: Mapping[str, Any]) -> C:
        """The checked config of ``params`` (aliases allowed; ``TypeError`` for unknown names)."""
        return build_config(self.config_class, self.canonical(params))

    def canonical(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """``params`` under our names; giving one parameter under two names with two values is a ``TypeError``."""
        out = dict(params)
        for alias, name in self.aliases.items():
            if alias in out:
                value = out.pop(alias)
                if name in out and out[name] != value:
                    raise TypeError(
                        f"{self.config_class.label}: {alias!r} is another name for {name!r}; give only one of them"
                    )
                out[name] = value
        return out

    def __repr__(self) -> str:
        return f"<Family {self.config_class.label}: {self.config_class.__name__}>"

"""Hyperparameter dataclasses whose fields say their type and range, checked when a config is made.

A field's type is its annotation (read with ``typing.get_type_hints``):
``bool`` takes only ``True``/``False``, ``int`` any integer but a bool,
``float`` any finite real number (an integer too), ``Literal[...]`` its
values, ``X | None`` also ``None``.  Its range comes from :func:`hyperparameter`
(``ge``/``gt``/``le``/``lt``), declared once where the field is introduced: a
subclass that only changes a default keeps it.  A value of the wrong type
raises ``TypeError``, one out of range or not among the choices ``ValueError``;
both name the field, the value and what it may be.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import numbers
import types
import typing
from typing import Any, Literal


@dataclasses.dataclass(frozen=True)
class Bounds:
    """The interval a number must lie in; ``None`` leaves that side open."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None

    def __contains__(self, value: float) -> bool:
        # written so that NaN is outside every interval
        return (
            (self.ge is None or value >= self.ge)
            and (self.gt is None or value > self.gt)
            and (self.le is None or value <= self.le)
            and (self.lt is None or value < self.lt)
        )

    def __str__(self) -> str:
        low = f"[{self.ge:g}" if self.ge is not None else f"({self.gt:g}" if self.gt is not None else None
        high = f"{self.le:g}]" if self.le is not None else f"{self.lt:g})" if self.lt is not None else None
        if low and high:
            return f"in {low}, {high}"
        if low:
            return f">= {self.ge:g}" if self.ge is not None else f"> {self.gt:g}"
        if high:
            return f"<= {self.le:g}" if self.le is not None else f"< {self.lt:g}"
        return ""


def hyperparameter(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
) -> Any:
    """A config field with a ``default`` and the range its value must lie in (``ge``: >=, ``gt``: >, ...)."""
    return dataclasses.field(default=default, metadata={"bounds": Bounds(ge, gt, le, lt)})


def _is(value: Any, kind: type) -> bool:
    """Whether ``value`` counts as ``kind``: bools only as bool, integers as floats too."""
    if kind is type(None):
        return value is None
    if kind is bool:
        return isinstance(value, bool)
    if kind is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if kind is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    return isinstance(value, kind)


def _alternatives(hint: Any) -> list[Any]:
    """The members of a union annotation (``int | None``: ``int``, ``NoneType``), else the annotation."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return [part for arg in typing.get_args(hint) for part in _alternatives(arg)]
    return [hint]


@dataclasses.dataclass(frozen=True)
class Rule:
    """What one field accepts: value types, literal choices and a range for numbers."""

    kinds: tuple[type, ...]
    choices: tuple[Any, ...]
    bounds: Bounds

    @classmethod
    def of(cls, hint: Any, bounds: Bounds) -> Rule:
        parts = _alternatives(hint)
        literals = [p for p in parts if typing.get_origin(p) is Literal]
        kinds = tuple(p for p in parts if typing.get_origin(p) is not Literal)
        return cls(kinds, tuple(c for p in literals for c in typing.get_args(p)), bounds)

    def describe(self) -> str:
        """``"None or an integer >= 1"``, ``"True, False or 'batch'"``, ``"a number in (0, 1]"``, ..."""
        rest = f" {self.bounds}" if str(self.bounds) else ""
        words = ["None"] if type(None) in self.kinds else []
        for kind in self.kinds:
            if kind is bool:
                words += ["True", "False"]
            elif kind in (int, float):
                words.append(("an integer" if kind is int else "a number") + rest)
            elif kind is not type(None):
                words.append("a string" if kind is str else kind.__name__)
        words += [repr(c) for c in self.choices]
        return ", ".join(words[:-1]) + f" or {words[-1]}" if len(words) > 1 else words[0]

    def check(self, owner: str, value: Any) -> None:
        """Raise if ``value`` is not of this rule's types, choices or range."""
        chosen = any(_is(value, type(c)) and value == c for c in self.choices)
        if not chosen and not any(_is(value, k) for k in self.kinds):
            wrong_choice = any(_is(value, type(c)) for c in self.choices)  # a string, but not one of them
            raise (ValueError if wrong_choice else TypeError)(f"{owner} must be {self.describe()}, got {value!r}")
        if chosen or not _is(value, float):
            return
        if value not in self.bounds or not (isinstance(value, numbers.Integral) or math.isfinite(value)):
            raise ValueError(f"{owner} must be {self.describe()}, got {value!r}")


@functools.cache
def rules(config_class: type) -> dict[str, Rule]:
    """Each field's :class:`Rule`; the range is the one declared nearest in the class's MRO."""
    hints = typing.get_type_hints(config_class)
    out = {}
    for field in dataclasses.fields(config_class):
        declared = (vars(klass).get("__dataclass_fields__", {}).get(field.name) for klass in config_class.__mro__)
        bounds = next((f.metadata["bounds"] for f in declared if f is not None and "bounds" in f.metadata), Bounds())
        out[field.name] = Rule.of(hints[field.name], bounds)
    return out


def check_count(owner: str, value: Any, ge: int = 1) -> None:
    """Raise unless ``value`` is an integer >= ``ge`` (``TypeError``/``ValueError`` naming ``owner``)."""
    Rule((int,), (), Bounds(ge=ge)).check(owner, value)


def check_config(config: Any) -> None:
    """Raise ``TypeError`` (wrong type) or ``ValueError`` (out of range) for the first refused field."""
    name = type(config).__name__
    for field, rule in rules(type(config)).items():
        rule.check(f"{name}.{field}", getattr(config, field))


def check_hyperparameters(owner: str, config_class: type, given: dict[str, Any]) -> None:
    """Refuse names ``config_class`` does not have (``TypeError`` with the close matches and the valid names)."""
    names = [f.name for f in dataclasses.fields(config_class)]
    unknown = [k for k in given if k not in names]
    if unknown:
        hints = []
        for key in unknown:
            close = difflib.get_close_matches(key, names, n=1)
            hints.append(repr(key) + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise TypeError(
            f"{owner} has no hyperparameter {', '.join(hints)}: {owner} does not use it; "
            f"its hyperparameters are {', '.join(sorted(names))}"
        )


@dataclasses.dataclass
class AlgorithmConfig:
    """The hyperparameters every algorithm has (EPyMARL's names); each algorithm's config adds its own.

    The algorithms of this class learn from the team reward (``team_reward``);
    :class:`OwnRewardsConfig` adds the choice of each agent's own reward.
    """

    learning_rate: float = hyperparameter(5e-4, gt=0)
    gamma: float = hyperparameter(0.99, gt=0, le=1)  # the discount
    hidden_dim: int = hyperparameter(64, ge=1)
    use_rnn: bool = False
    share_parameters: bool = True
    add_agent_id: bool = True
    grad_norm_clip: float = hyperparameter(10.0, gt=0)
    standardise_rewards: bool | Literal["batch"] = True  # True: running statistics; "batch": per batch (appendix B)
    reward_scalarisation: Literal["sum", "mean"] = "sum"  # the team reward: the sum or the mean of the agents'
    n_envs: int = hyperparameter(1, ge=1)  # envs stepped together

    def __post_init__(self) -> None:
        """Refuse values of the wrong type or range (``use_rnn="False"`` would otherwise count as true)."""
        check_config(self)

    @property
    def team_reward(self) -> bool:
        """Whether every agent trains on the team reward (the sum or mean of the agents' rewards)."""
        return True


@dataclasses.dataclass
class OwnRewardsConfig(AlgorithmConfig):
    """For the algorithms that can also train each agent on its own reward (general-sum tasks)."""

    common_reward: bool = True  # False: each agent learns from its own reward

    @property
    def team_reward(self) -> bool:
        return self.common_reward


TABLE_START = "<!-- hyperparameters: generated by `python tools/hyperparameter_table.py` -->"
TABLE_END = "<!-- end of the generated hyperparameters -->"


def _cell(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, int):
        return f"{value:,}".replace(",", "_") if value >= 10_000 else str(value)
    return f"`{value!r}`"


def defaults_table(algorithms: dict[str, Any]) -> str:
    """A markdown table: every hyperparameter, what it may be, and each algorithm's default ("-": not its own)."""
    configs = {name: cls.config_class for name, cls in algorithms.items()}
    names: dict[str, Rule] = {}
    for config_class in configs.values():
        for field, rule in rules(config_class).items():
            names.setdefault(field, rule)
    defaults = {name: config_class() for name, config_class in configs.items()}
    lines = [
        "| hyperparameter | may be | " + " | ".join(configs) + " |",
        "|---|---|" + "---|" * len(configs),
    ]
    for field, rule in names.items():
        cells = [_cell(getattr(d, field)) if hasattr(d, field) else "-" for d in defaults.values()]
        lines.append(f"| `{field}` | {rule.describe()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)

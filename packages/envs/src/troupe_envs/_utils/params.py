"""Every family's parameters as a checked dataclass: one mechanism for types, ranges and names.

A family's config is a frozen dataclass deriving from :class:`Params`.  When
it is built, each field is checked against its annotation (read with
``typing.get_type_hints``) and the range declared with :func:`param`, and is
stored in a canonical form (numpy scalars become Python ones, lists of a
tuple field become tuples); a bad value raises ``TypeError`` (wrong type) or
``ValueError`` (out of range) naming the parameter, the value and what is
allowed.  The annotations understood:

- ``bool`` (only ``True``/``False``, numpy bools included), ``int`` (not a
  bool), ``float`` (a finite int or float, not a bool), ``str``, ``None``;
- ``X | Y`` (``X | None`` allows None), ``Literal["a", "b"]`` (str choices);
- ``tuple[X, ...]``, ``tuple[X, Y]`` and ``Sequence[X]`` (a tuple or list);
- ``Mapping[K, V]`` and ``Callable[..., R]`` (the value must be callable).

A range (``ge``, ``gt``, ``le``) applies to every number of a value: an int
field's value, or each entry of a tuple field.  Checks across fields go in
the subclass's ``__post_init__``, after ``super().__post_init__()``.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import difflib
import functools
import math
import reprlib
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Literal, TypeVar, Union

import numpy as np

C = TypeVar("C", bound="Params")
_NO = object()  # "the value does not have this type"


@dataclasses.dataclass(frozen=True)
class Bounds:
    """The allowed range of every number in a parameter's value."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None

    def allow(self, x: float) -> bool:
        return (
            (self.ge is None or x >= self.ge) and (self.gt is None or x > self.gt) and (self.le is None or x <= self.le)
        )

    def __str__(self) -> str:
        if self.le is not None and (self.ge is not None or self.gt is not None):
            low = f"[{self.ge:g}" if self.ge is not None else f"({self.gt:g}"
            return f"in {low}, {self.le:g}]"
        if self.ge is not None:
            return f">= {self.ge:g}"
        if self.gt is not None:
            return f"> {self.gt:g}"
        return f"<= {self.le:g}" if self.le is not None else ""


def param(
    default: Any, *, ge: float | None = None, gt: float | None = None, le: float | None = None, note: str = ""
) -> Any:
    """A dataclass field with a range; ``note`` says why (it is added to the error message)."""
    return dataclasses.field(default=default, metadata={"bounds": Bounds(ge, gt, le), "note": note})


class Params:
    """Base of a family's frozen config dataclass: checks every field when the config is built."""

    #: names the config in messages, e.g. ``"lbf"`` or ``"mpe spread"``
    label: ClassVar[str]

    def __post_init__(self) -> None:
        for name, hint, bounds, note in _field_specs(type(self)):
            value = getattr(self, name)
            canonical = _canonical(value, hint)
            if canonical is _NO or not _allowed(canonical, hint, bounds):
                wanted = _describe(hint, bounds) + (f" ({note})" if note else "")
                got = reprlib.repr(value) + ("" if canonical is not _NO else f" ({_a(type(value).__name__)})")
                error = ValueError if canonical is not _NO else TypeError
                raise error(f"{self.label}: {name} must be {wanted}, got {got}")
            object.__setattr__(self, name, canonical)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """The names of the parameters, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]


def build_config(config_cls: type[C], params: Mapping[str, Any]) -> C:
    """``config_cls(**params)``, after checking that every name is a parameter (a ``TypeError`` names others)."""
    names = config_cls.parameter_names()
    unknown = [k for k in params if k not in names]
    if unknown:
        hints = []
        for k in unknown:
            close = difflib.get_close_matches(k, names, n=1)
            hints.append(f"{k!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise TypeError(f"{config_cls.label}: unknown parameter {', '.join(hints)}; parameters are: {', '.join(names)}")
    return config_cls(**params)


# ------------------------------------------------------------------ the checks
@functools.cache
def _field_specs(cls: type) -> tuple[tuple[str, Any, Bounds, str], ...]:
    """``(name, type hint, bounds, note)`` of every field of a config class."""
    hints = typing.get_type_hints(cls)
    return tuple(
        (f.name, hints[f.name], f.metadata.get("bounds", Bounds()), f.metadata.get("note", ""))
        for f in dataclasses.fields(cls)
    )


def _is_union(origin: Any) -> bool:
    return origin is Union or origin is types.UnionType


def _is_variadic(args: tuple[Any, ...]) -> bool:
    """``tuple[X, ...]`` rather than ``tuple[X, Y]``."""
    return len(args) == 2 and args[1] is Ellipsis


def _is_sequence(value: Any) -> bool:
    return isinstance(value, collections.abc.Sequence) and not isinstance(value, str | bytes)


def _number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)


# the canonical form of a value of each plain type, or _NO
_PLAIN: dict[Any, Callable[[Any], Any]] = {
    bool: lambda v: bool(v) if isinstance(v, bool | np.bool_) else _NO,
    int: lambda v: int(v) if isinstance(v, int | np.integer) and not isinstance(v, bool) else _NO,
    float: lambda v: float(v) if _number(v) else _NO,
    str: lambda v: str(v) if isinstance(v, str) else _NO,
    type(None): lambda v: None if v is None else _NO,
}


def _canonical(value: Any, hint: Any) -> Any:
    """``value`` in its canonical form if it has type ``hint``, else ``_NO``."""
    if hint in _PLAIN:
        return _PLAIN[hint](value)
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if _is_union(origin):
        for option in args:
            out = _canonical(value, option)
            if out is not _NO:
                return out
        return _NO
    if origin is Literal:
        return str(value) if isinstance(value, str) else _NO  # the choices are checked by _allowed
    if origin is tuple or origin is collections.abc.Sequence:
        if not _is_sequence(value):
            return _NO
        if origin is tuple and not _is_variadic(args):
            if len(value) != len(args):
                return _NO
            entries = [_canonical(v, a) for v, a in zip(value, args)]
        else:
            entries = [_canonical(v, args[0]) for v in value]
        return _NO if any(e is _NO for e in entries) else tuple(entries)
    if origin is collections.abc.Mapping:
        if not isinstance(value, collections.abc.Mapping):
            return _NO
        items = [(_canonical(k, args[0]), _canonical(v, args[1])) for k, v in value.items()]
        return _NO if any(k is _NO or v is _NO for k, v in items) else dict(items)
    if origin is collections.abc.Callable:
        return value if callable(value) else _NO
    raise TypeError(f"Params cannot check the annotation {hint!r}")


def _allowed(value: Any, hint: Any, bounds: Bounds) -> bool:
    """Whether a value of type ``hint`` (in canonical form) is one of the choices and within ``bounds``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if _is_union(origin):
        return any(_canonical(value, a) is not _NO and _allowed(value, a, bounds) for a in args)
    if hint is int:
        return bounds.allow(value)
    if hint is float:
        return math.isfinite(value) and bounds.allow(value)
    if origin is Literal:
        return value in args
    if origin is tuple and not _is_variadic(args):
        return all(_allowed(v, a, bounds) for v, a in zip(value, args))
    if origin is tuple or origin is collections.abc.Sequence:
        return all(_allowed(v, args[0], bounds) for v in value)
    return True


def _a(noun: str) -> str:
    return f"{'an' if noun[0] in 'aeiou' else 'a'} {noun}"


def _describe(hint: Any, bounds: Bounds, plural: bool = False) -> str:
    """What a value of type ``hint`` within ``bounds`` is, in words."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    limit = f" {bounds}" if str(bounds) else ""
    if _is_union(origin):
        parts = [_describe(a, bounds, plural) for a in args if a is not type(None)]
        return " or ".join(parts + ["None"] * (type(None) in args))
    if hint is bool:
        return "bools (True or False)" if plural else "a bool (True or False)"
    if hint is int:
        return ("ints" if plural else "an int") + limit
    if hint is float:
        return ("finite numbers" if plural else "a finite number") + limit
    if hint is str:
        return "strs" if plural else "a str"
    if origin is Literal:
        choices = [repr(a) for a in args]
        text = " or ".join([", ".join(choices[:-1]), choices[-1]] if len(choices) > 1 else choices)
        return f"any of {', '.join(choices)}" if plural else text
    if origin is tuple and not _is_variadic(args):
        if len(set(args)) == 1:
            return f"a tuple of {len(args)} {_describe(args[0], bounds, True)}"
        return f"a tuple ({', '.join(_describe(a, bounds) for a in args)})"
    if origin is tuple or origin is collections.abc.Sequence:
        return f"a tuple or list of {_describe(args[0], bounds, True)}"
    if origin is collections.abc.Mapping:
        return f"a dict from {_describe(args[0], bounds, True)} to {_describe(args[1], bounds, True)}"
    if origin is collections.abc.Callable:
        return "callables" if plural else "a callable"
    raise TypeError(f"Params cannot check the annotation {hint!r}")

"""Turning keyword arguments into a validated config, with helpful errors."""

from __future__ import annotations

import difflib
from typing import Any, TypeVar

C = TypeVar("C")


def build_config(config_cls: type[C], params: dict[str, Any], where: str, aliases: dict[str, str] | None = None) -> C:
    """``config_cls(**params)`` after checking that every name is a parameter.

    ``aliases`` maps alternative names (such as the original package's) to
    ours; giving both spellings of one parameter is an error.
    """
    names = config_cls.parameter_names()  # type: ignore[attr-defined]
    params = dict(params)
    for alias, name in (aliases or {}).items():
        if alias in params:
            value = params.pop(alias)
            if name in params and params[name] != value:
                raise TypeError(f"{where}: {alias!r} is another name for {name!r}; give only one of them")
            params[name] = value
    unknown = [k for k in params if k not in names]
    if unknown:
        hints = []
        for k in unknown:
            close = difflib.get_close_matches(k, names, n=1)
            hints.append(f"{k!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise TypeError(f"{where}: unknown parameter {', '.join(hints)}; parameters are: {', '.join(names)}")
    return config_cls(**params)

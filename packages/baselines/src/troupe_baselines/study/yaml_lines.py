"""YAML that remembers where each key and item was, so a refused study file names the line.

Mappings load as :class:`Located` (a dict) and lists as :class:`LocatedList`,
each with ``line`` (where it starts) and ``lines`` (the line of each key or
item).  A key given twice is refused, and ``1e-4`` reads as a number (YAML 1.1
wants ``1.0e-4``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml


class StudyError(ValueError):
    """A study file, preset or option that is refused; the message names the problem, where, and the fix."""


class Located(dict):
    line: int = 0
    lines: dict[Any, int]

    def line_of(self, key: Any) -> int:
        return getattr(self, "lines", {}).get(key, self.line)


class LocatedList(list):
    line: int = 0
    lines: list[int]

    def line_of(self, index: int) -> int:
        lines = getattr(self, "lines", [])
        return lines[index] if index < len(lines) else self.line


class _Loader(yaml.SafeLoader):
    pass


def _mapping(loader: _Loader, node: yaml.MappingNode) -> Located:
    loader.flatten_mapping(node)
    out = Located()
    out.line, out.lines = node.start_mark.line + 1, {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if key in out:
            raise StudyError(f"line {line}: {key!r} is given twice (first on line {out.lines[key]}); keep one")
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = line
    return out


def _sequence(loader: _Loader, node: yaml.SequenceNode) -> LocatedList:
    out = LocatedList(loader.construct_object(child, deep=True) for child in node.value)
    out.line, out.lines = node.start_mark.line + 1, [child.start_mark.line + 1 for child in node.value]
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_yaml(path: str | Path) -> Any:
    """The YAML file at ``path`` with line numbers; unreadable or invalid YAML is a :class:`StudyError`."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise StudyError(f"{path}: cannot read it ({err.strerror}); give a study file (YAML)") from None
    return loads(text, str(path))


def loads(text: str, name: str = "<study>") -> Any:
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except StudyError as err:
        raise StudyError(f"{name}: {err}") from None
    except yaml.YAMLError as err:
        where = getattr(err, "problem_mark", None)
        line = f"line {where.line + 1}: " if where is not None else ""
        problem = getattr(err, "problem", None) or str(err)
        raise StudyError(f"{name}: {line}not valid YAML ({problem})") from None

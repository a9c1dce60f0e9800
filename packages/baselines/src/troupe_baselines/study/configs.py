"""The configurations of a study: named configs, fixed values, grids, and what each family changes.

:func:`resolve` turns an algorithm's configuration entries into the list of
``(name, hyperparameters)`` it trains on a family's tasks; a grid gives one
configuration per point, named ``<entry>-<index>`` in the order of the sorted
keys.  :func:`check_configs` resolves every one for every family of the study
before anything runs, so a misspelt or out-of-range hyperparameter is refused
with its line.
"""

from __future__ import annotations

import itertools
import re
from typing import Any

from troupe_baselines import ALGORITHMS
from troupe_baselines.study.yaml_lines import StudyError

CONFIG_KEYS = ("use", "set", "grid", "family")
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _line(node: Any, key: Any) -> str:
    line = node.line_of(key) if hasattr(node, "line_of") else 0
    return f"line {line}: " if line else ""


def normalise(node: Any, key: Any, where: str, family_level: bool = False) -> dict[str, Any]:
    """One configuration entry as ``{use: [...], set: {...}, grid: {...}, family: {FAMILY: entry}}``."""
    entry = node[key]
    if entry is None:
        entry = {}
    if isinstance(entry, str):
        entry = {"use": entry}
    if not isinstance(entry, dict):
        raise StudyError(f"{_line(node, key)}{where} must be a mapping or a named config, got {entry!r}")
    if not any(k in CONFIG_KEYS for k in entry):
        entry = {"set": entry}  # a plain mapping of hyperparameters
    allowed = CONFIG_KEYS[:3] if family_level else CONFIG_KEYS
    unknown = [k for k in entry if k not in allowed]
    if unknown:
        raise StudyError(
            f"{_line(entry, unknown[0])}{where} has no key {unknown[0]!r}; a configuration takes "
            f"{', '.join(allowed)} (or a plain mapping of hyperparameters)"
        )
    use = entry.get("use", [])
    use = [use] if isinstance(use, str) else list(use)
    for name in use:
        from troupe_baselines.study.presets import named_config

        try:
            named_config(name)
        except StudyError as err:
            raise StudyError(f"{_line(entry, 'use')}{where}: {err}") from None
    grid = entry.get("grid") or {}
    for k, values in grid.items():
        if not isinstance(values, list) or not values:
            raise StudyError(f"{_line(grid, k)}{where}: grid.{k} must be a non-empty list of values, got {values!r}")
    out = {"use": use, "set": dict(entry.get("set") or {}), "grid": {k: list(v) for k, v in grid.items()}}
    if not family_level:
        families = entry.get("family") or {}
        out["family"] = {f: normalise(families, f, f"{where}.family.{f}", True) for f in families}
    return out


def check_configs(node: Any, spec: Any, families: set[str]) -> dict[str, dict[str, Any]]:
    """The normalised ``{label: {config name: entry}}`` of the study file's ``configs``, each checked."""
    raw = node.get("configs") or {}
    if not isinstance(raw, dict):
        raise StudyError(f"{_line(node, 'configs')}configs must be a mapping: algorithm -> {{config name: config}}")
    labels = [a.label for a in spec.algorithms]
    out: dict[str, dict[str, Any]] = {}
    for label in raw:
        if label not in labels:
            raise StudyError(
                f"{_line(raw, label)}configs names {label!r}, which is not among the study's algorithms "
                f"({', '.join(labels)}); add it to algorithms or remove its configs"
            )
        entries = raw[label] or {}
        if not isinstance(entries, dict) or not entries:
            raise StudyError(f"{_line(raw, label)}configs.{label} must map config names to configurations")
        for name in entries:
            if not isinstance(name, str) or not NAME.match(name):
                raise StudyError(f"{_line(entries, name)}config name {name!r}: use letters, digits, '_', '.', '-'")
        out[label] = {name: normalise(entries, name, f"configs.{label}.{name}") for name in entries}
        for name, entry in out[label].items():
            for family in sorted(families):
                try:
                    resolve(spec, label, family, {name: entry})
                except (TypeError, ValueError) as err:
                    raise StudyError(f"{_line(entries, name)}configs.{label}.{name} on {family}: {err}") from None
    for label in labels:
        out.setdefault(label, {"default": {"use": [], "set": {}, "grid": {}, "family": {}}})
    return out


def resolve(spec: Any, label: str, family: str, entries: dict[str, Any] | None = None) -> list[tuple[str, dict]]:
    """``[(config name, hyperparameters)]`` that ``label`` trains on the tasks of ``family``, checked."""
    from troupe_baselines.common.config import check_hyperparameters
    from troupe_baselines.study.presets import named_config

    algorithm = spec.algorithm(label)
    cls = ALGORITHMS[algorithm.algorithm]
    out = []
    for name, entry in (spec.configs[label] if entries is None else entries).items():
        layers = [entry, entry["family"].get(family, {"use": [], "set": {}, "grid": {}})]
        values: dict[str, Any] = dict(algorithm.fixed)
        for layer in layers:
            for used in layer["use"]:
                values.update(named_config(used))
            values.update(layer["set"])
        grid = layers[1]["grid"] or layers[0]["grid"]
        keys = sorted(grid)
        points = [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))] if grid else []
        for i, point in enumerate(points or [{}]):
            hyper = {**values, **point}
            check_hyperparameters(cls.name, cls.config_class, hyper)
            cls.config_class(**hyper)  # type and range checks
            out.append((f"{name}-{i:03d}" if points else name, hyper))
    return out

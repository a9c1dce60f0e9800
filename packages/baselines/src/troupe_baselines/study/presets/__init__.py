"""Presets shipped with the package: study files (``<name>.yaml``) and named configs (``configs/<name>.yaml``).

``paper-2020``, ``paper-2021``, ``paper-2021-search`` and ``smoke`` are study
files; ``paper-2021/qmix-lbf`` (with sharing) and ``paper-2021/qmix-lbf-ns``
(without) are the 2021 paper's selected hyperparameters (Tables 12-29), one per
algorithm and family, which a study's ``use:`` or ``troupe-train --config``
takes by name.
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path
from typing import Any

from troupe_baselines.study.yaml_lines import StudyError, load_yaml

_HERE = Path(str(resources.files(__name__)))


def data_file(name: str) -> Path:
    """A data file shipped with the presets (``speeds.yaml``, ``paper-2020-table3.csv``)."""
    return _HERE / "data" / name


def preset_names() -> list[str]:
    return sorted(p.stem for p in _HERE.glob("*.yaml"))


def config_names() -> list[str]:
    root = _HERE / "configs"
    return sorted(str(p.relative_to(root).with_suffix("")) for p in root.rglob("*.yaml"))


def preset_path(name: str) -> Path:
    """The study file of preset ``name``."""
    path = _HERE / f"{name}.yaml"
    if "/" in name or not path.is_file():
        raise StudyError(f"unknown preset {name!r}; the presets are {', '.join(preset_names())}")
    return path


def named_config_path(name: str) -> Path:
    """The YAML file of the named config ``name`` (e.g. ``paper-2021/qmix-lbf``)."""
    path = _HERE / "configs" / f"{name}.yaml"
    if ".." in name or not path.is_file():
        families = sorted({n.split("/")[0] for n in config_names()})
        raise StudyError(
            f"unknown named config {name!r}; the named configs are <set>/<algorithm>-<family>[-ns] of the sets "
            f"{', '.join(families)} (e.g. paper-2021/qmix-lbf); `troupe-study presets` lists them"
        )
    return path


@functools.cache
def _named(name: str) -> tuple[tuple[str, Any], ...]:
    data = load_yaml(named_config_path(name)) or {}
    return tuple(data.items())


def named_config(name: str) -> dict[str, Any]:
    """The hyperparameters of the named config ``name``."""
    return dict(_named(name))

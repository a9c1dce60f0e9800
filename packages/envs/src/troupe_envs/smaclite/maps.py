"""Battle maps as data: a JSON file per map (units, where they start, size, terrain, time limit).

A map file holds ``name``, ``size`` ``[width, height]``, ``time_limit`` (env
steps, SMAC's per map), ``unit_types`` (the order of the unit-type one-hot in
observations and state; empty when a map has one type per side, as SMAC),
``allies`` and ``enemies`` (groups ``{"unit": "marine", "count": 3, "at":
[x, y]}`` laid out in columns of up to six around ``at``, or single units
with ``"at"`` and no ``count``), and optionally ``terrain``: rows of ``"."``
(open) and ``"#"`` (wall), the first row at the top.  The agents are the
allies in file order; the enemies attack towards the allies' starting centre.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from troupe_envs.smaclite.units import UNIT_TYPES

MAPS_DIR = Path(__file__).parent / "maps"
COLUMN = 6


class MapError(ValueError):
    """A map file that cannot be played; the message names the file and the problem."""


@dataclass(frozen=True)
class MapSpec:
    name: str
    width: float
    height: float
    time_limit: int
    unit_types: tuple[str, ...]
    allies: tuple[str, ...]  # unit type of each agent
    enemies: tuple[str, ...]
    ally_pos: np.ndarray  # [n_allies, 2]
    enemy_pos: np.ndarray
    pathable: np.ndarray  # [height, width] bool, row 0 at y in [0, 1)
    description: str = ""

    @property
    def n_agents(self) -> int:
        return len(self.allies)

    @property
    def n_enemies(self) -> int:
        return len(self.enemies)


def available_maps() -> list[str]:
    return sorted(p.stem for p in MAPS_DIR.glob("*.json"))


def load_map(name_or_path: str | Path) -> MapSpec:
    """A shipped map by name (``"3m"``) or a map file by path."""
    path = Path(name_or_path)
    if path.suffix != ".json":
        path = MAPS_DIR / f"{name_or_path}.json"
        if not path.exists():
            raise MapError(f"unknown map {name_or_path!r}; shipped maps are {available_maps()}, or give a .json path")
    if not path.exists():
        raise MapError(f"{path}: no such map file")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise MapError(f"{path}: not valid JSON ({err})") from None
    return parse_map(data, str(path))


def _layout(groups: Any, where: str, side: float) -> tuple[list[str], list[list[float]]]:
    if not isinstance(groups, list) or not groups:
        raise MapError(f"{where}: needs a non-empty list of unit groups")
    units, positions = [], []
    for g in groups:
        unit = g.get("unit") if isinstance(g, dict) else None
        if unit not in UNIT_TYPES:
            raise MapError(f"{where}: unknown unit {unit!r}; units are {sorted(UNIT_TYPES)}")
        at = g.get("at")
        if not (isinstance(at, list) and len(at) == 2):
            raise MapError(f"{where}: group {g} needs 'at': [x, y]")
        count = int(g.get("count", 1))
        if count < 1:
            raise MapError(f"{where}: group {g} needs count >= 1")
        spacing = 2 * UNIT_TYPES[unit].radius + 0.3
        for k in range(count):
            col, row = divmod(k, COLUMN)
            in_col = min(COLUMN, count - col * COLUMN)
            positions.append([at[0] + side * col * spacing, at[1] + (row - (in_col - 1) / 2) * spacing])
            units.append(unit)
    return units, positions


def parse_map(data: dict[str, Any], where: str = "map") -> MapSpec:
    try:
        width, height = (float(v) for v in data["size"])
        time_limit = int(data["time_limit"])
        name = str(data["name"])
    except (KeyError, TypeError, ValueError) as err:
        raise MapError(f"{where}: needs 'name', 'size' [width, height] and 'time_limit' ({err})") from None
    if time_limit < 1 or not (width > 0 and height > 0):
        raise MapError(f"{where}: needs a positive 'size' and a 'time_limit' of at least 1 step")
    allies, ally_pos = _layout(data.get("allies"), f"{where} allies", -1.0)
    enemies, enemy_pos = _layout(data.get("enemies"), f"{where} enemies", 1.0)
    types = tuple(data.get("unit_types") or ())
    for unit in (*allies, *enemies):
        if types and unit not in types:
            raise MapError(f"{where}: unit {unit!r} is missing from unit_types {list(types)}")
    terrain = data.get("terrain")
    if terrain is None:
        pathable = np.ones((math.ceil(height), math.ceil(width)), bool)
    else:
        rows = [str(r) for r in terrain]
        if len(rows) != math.ceil(height) or any(len(r) != math.ceil(width) for r in rows):
            raise MapError(f"{where}: terrain must be {math.ceil(height)} rows of {math.ceil(width)} characters")
        pathable = np.array([[c != "#" for c in r] for r in reversed(rows)], bool)
    for pos, unit in zip([*ally_pos, *enemy_pos], [*allies, *enemies]):
        x, y = pos
        if not (0 <= x < width and 0 <= y < height) or not pathable[int(y), int(x)]:
            raise MapError(f"{where}: a {unit} starts at {pos}, outside the open ground")
    return MapSpec(
        name,
        width,
        height,
        time_limit,
        types,
        tuple(allies),
        tuple(enemies),
        np.array(ally_pos, np.float64),
        np.array(enemy_pos, np.float64),
        pathable,
        str(data.get("description", "")),
    )

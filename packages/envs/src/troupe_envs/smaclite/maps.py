"""Battle maps as data: a JSON file per map (units, where they start, size, terrain, time limit).

A map file holds ``name``, ``size`` ``[width, height]``, ``time_limit`` (env
steps, SMAC's per map), ``unit_types`` (the order of the unit-type one-hot in
observations and state; empty when a map has one type per side, as SMAC),
``allies`` and ``enemies`` (groups ``{"at": [x, y], "units": {"stalker": 2,
"zealot": 3}}``, or ``{"at": [x, y], "unit": "marine", "count": 3}`` for one
type), optionally ``attack_point`` (where the enemy AI attack-moves to; the
allies' starting centre by default) and ``terrain``: rows of ``"."`` (open)
and ``"#"`` (wall), the first row at the top.  The agents are the allies in
file order, each group's units in the order it lists them.

A group stands as SMAClite lays its groups out: a square of ``ceil(sqrt(n))``
units a row, filled row by row, units 0.05 apart edge to edge and centred on
``at``; allies fill from the lower left (east, then north), enemies mirror
them from the upper right, so that equal groups face each other.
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
GAP = 0.05  # between the units of a group, edge to edge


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
    attack_point: np.ndarray  # [2]: where the enemies attack-move to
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


def _group_units(group: Any, where: str) -> list[str]:
    """The unit types of one group, in its order."""
    if not isinstance(group, dict):
        raise MapError(f"{where}: a group is an object with 'at' and 'units' (or 'unit' and 'count'), got {group!r}")
    counts = group.get("units", {group.get("unit"): group.get("count", 1)})
    if not isinstance(counts, dict) or not counts:
        raise MapError(f"{where}: group {group} needs 'units': {{type: count, ...}}")
    units = []
    for unit, count in counts.items():
        if unit not in UNIT_TYPES:
            raise MapError(f"{where}: unknown unit {unit!r}; units are {sorted(UNIT_TYPES)}")
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise MapError(f"{where}: group {group} needs counts >= 1, got {count!r} for {unit!r}")
        units += [unit] * count
    return units


def _square(units: list[str], at: tuple[float, float], mirror: float) -> list[list[float]]:
    """Centres of a group's units laid out as a square around ``at`` (``mirror`` -1 for the enemies)."""
    side = math.ceil(math.sqrt(len(units)))
    rows = [[UNIT_TYPES[u].radius for u in units[k : k + side]] for k in range(0, side * side, side)]
    row_radius = [max(row, default=0.0) for row in rows]
    height = 2 * sum(row_radius) + (side - 1) * GAP
    width = max(2 * sum(row) for row in rows)
    x0, y = at[0] - mirror * width / 2, at[1] - mirror * height / 2
    below = 0.0  # the radius of the row below
    centres = []
    for row, radius in zip(rows, row_radius):
        y += mirror * (below + radius)
        x, left = x0, 0.0
        for r in row:
            x += mirror * (left + r)
            centres.append([x, y])
            x += mirror * GAP
            left = r
        y += mirror * GAP
        below = radius
    return centres


def _layout(groups: Any, where: str, mirror: float) -> tuple[list[str], list[list[float]]]:
    if not isinstance(groups, list) or not groups:
        raise MapError(f"{where}: needs a non-empty list of unit groups")
    units, positions = [], []
    for g in groups:
        members = _group_units(g, where)
        at = g.get("at")
        if not (isinstance(at, list) and len(at) == 2 and all(isinstance(v, int | float) for v in at)):
            raise MapError(f"{where}: group {g} needs 'at': [x, y]")
        units += members
        positions += _square(members, (float(at[0]), float(at[1])), mirror)
    return units, positions


def _open(pathable: np.ndarray, width: float, height: float, point: Any) -> bool:
    x, y = point
    return bool(0 <= x < width and 0 <= y < height and pathable[int(y), int(x)])


def parse_map(data: dict[str, Any], where: str = "map") -> MapSpec:
    try:
        width, height = (float(v) for v in data["size"])
        time_limit = int(data["time_limit"])
        name = str(data["name"])
    except (KeyError, TypeError, ValueError) as err:
        raise MapError(f"{where}: needs 'name', 'size' [width, height] and 'time_limit' ({err})") from None
    if time_limit < 1 or not (width > 0 and height > 0):
        raise MapError(f"{where}: needs a positive 'size' and a 'time_limit' of at least 1 step")
    allies, ally_pos = _layout(data.get("allies"), f"{where} allies", 1.0)
    enemies, enemy_pos = _layout(data.get("enemies"), f"{where} enemies", -1.0)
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
        if not _open(pathable, width, height, pos):
            raise MapError(f"{where}: a {unit} starts at {[round(v, 3) for v in pos]}, outside the open ground")
    attack = data.get("attack_point", np.mean(ally_pos, axis=0).tolist())
    if not (isinstance(attack, list) and len(attack) == 2 and _open(pathable, width, height, attack)):
        raise MapError(f"{where}: 'attack_point' must be [x, y] on open ground, got {attack!r}")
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
        np.array(attack, np.float64),
        str(data.get("description", "")),
    )

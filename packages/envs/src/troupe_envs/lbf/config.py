"""Parameters of a Level-Based Foraging game, validated once at construction."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

LevelSpec = int | Sequence[int]


def _per_item(value: LevelSpec | None, count: int, name: str) -> tuple[int, ...] | None:
    """Expand a scalar level to one per item, or check a per-item sequence."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an int or a sequence of ints, got {value!r}")
    if isinstance(value, int):
        values = (value,) * count
    else:
        values = tuple(value)
        if len(values) != count:
            raise ValueError(
                f"{name} has {len(values)} entries but there are {count} items; "
                f"give a single int or exactly {count} values"
            )
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} entries must be ints >= 1, got {value!r}")
    return values


@dataclass(frozen=True)
class LBFConfig:
    """All parameters of the original ``lbforaging.ForagingEnv`` (v3 rules).

    ``field_size`` may be an int (square grid) or ``(rows, cols)``.
    ``max_food_level=None`` means "the sum of the three lowest player levels
    drawn this episode", as in the original.  ``max_cycles`` is the time limit
    (the original calls it ``max_episode_steps``); reaching it is a truncation.
    """

    players: int = 2
    field_size: int | tuple[int, int] = 8
    max_num_food: int = 3
    sight: int | None = None
    max_cycles: int = 50
    force_coop: bool = False
    min_player_level: LevelSpec = 1
    max_player_level: LevelSpec = 2
    min_food_level: LevelSpec = 1
    max_food_level: LevelSpec | None = None
    normalize_reward: bool = True
    grid_observation: bool = False
    observe_agent_levels: bool = True
    penalty: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.players, bool) or not isinstance(self.players, int) or self.players < 1:
            raise ValueError(f"players must be an int >= 1, got {self.players!r}")
        rows, cols = self.shape
        if rows < 3 or cols < 3:
            raise ValueError(
                f"field_size must be at least 3x3 (food spawns away from the border), got {self.field_size!r}"
            )
        if self.players > rows * cols:
            raise ValueError(f"{self.players} players do not fit on a {rows}x{cols} field")
        if not isinstance(self.max_num_food, int) or self.max_num_food < 1:
            raise ValueError(f"max_num_food must be an int >= 1, got {self.max_num_food!r}")
        if self.sight is not None and (not isinstance(self.sight, int) or self.sight < 1):
            raise ValueError(f"sight must be an int >= 1 or None (full view), got {self.sight!r}")
        if not isinstance(self.max_cycles, int) or self.max_cycles < 1:
            raise ValueError(f"max_cycles must be an int >= 1, got {self.max_cycles!r}")
        if not isinstance(self.penalty, int | float) or self.penalty < 0:
            raise ValueError(f"penalty must be a number >= 0, got {self.penalty!r}")
        pmin = self.player_level_bounds[0]
        pmax = self.player_level_bounds[1]
        for i, (lo, hi) in enumerate(zip(pmin, pmax, strict=True)):
            if lo > hi:
                raise ValueError(f"min_player_level {lo} > max_player_level {hi} for player {i}")
        fmin, fmax = self.food_level_bounds
        if fmax is not None:
            for i, (lo, hi) in enumerate(zip(fmin, fmax, strict=True)):
                if lo > hi:
                    raise ValueError(f"min_food_level {lo} > max_food_level {hi} for food {i}")

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @property
    def shape(self) -> tuple[int, int]:
        size = self.field_size
        if isinstance(size, int) and not isinstance(size, bool):
            return size, size
        try:
            rows, cols = size
        except (TypeError, ValueError):
            raise ValueError(f"field_size must be an int or (rows, cols), got {size!r}") from None
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (rows, cols)):
            raise ValueError(f"field_size must be an int or (rows, cols), got {size!r}")
        return rows, cols

    @property
    def view(self) -> int:
        """The sight radius in use; ``None`` means the whole field."""
        return max(self.shape) if self.sight is None else self.sight

    @property
    def player_level_bounds(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        lo = _per_item(self.min_player_level, self.players, "min_player_level")
        hi = _per_item(self.max_player_level, self.players, "max_player_level")
        assert lo is not None and hi is not None
        return lo, hi

    @property
    def food_level_bounds(self) -> tuple[tuple[int, ...], tuple[int, ...] | None]:
        lo = _per_item(self.min_food_level, self.max_num_food, "min_food_level")
        assert lo is not None
        return lo, _per_item(self.max_food_level, self.max_num_food, "max_food_level")

    @property
    def max_player_level_value(self) -> int:
        return max(self.player_level_bounds[1])

    @property
    def max_food_level_value(self) -> int:
        """Upper bound of any food level (used by the observation bounds)."""
        fmax = self.food_level_bounds[1]
        if fmax is not None:
            return max(fmax)
        return sum(sorted(self.player_level_bounds[1])[:3])

"""Parameters of a Level-Based Foraging game, validated once at construction."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from troupe_envs._utils.params import Params, param

LevelSpec = int | Sequence[int]


def _per_item(value: LevelSpec | None, count: int, name: str) -> tuple[int, ...] | None:
    """Expand a scalar level to one per item, or check the length of a per-item tuple (checked, canonical)."""
    if value is None:
        return None
    if isinstance(value, int):
        return (value,) * count
    if len(value) != count:
        raise ValueError(
            f"lbf: {name} has {len(value)} entries but there are {count} items; "
            f"give a single int or exactly {count} values"
        )
    return value


@dataclass(frozen=True)
class LBFConfig(Params):
    """All parameters of the original ``lbforaging.ForagingEnv`` (v3 rules).

    ``field_size`` may be an int (square grid) or ``(rows, cols)``.
    ``max_food_level=None`` means "the sum of the three lowest player levels
    drawn this episode", as in the original.  ``max_cycles`` is the time limit
    (the original calls it ``max_episode_steps``); reaching it is a truncation.
    """

    label = "lbf"
    players: int = param(2, ge=1)
    field_size: int | tuple[int, int] = param(8, ge=3, note="at least 3x3: food spawns away from the border")
    max_num_food: int = param(3, ge=1)
    sight: int | None = param(None, ge=1, note="None sees the whole field")
    max_cycles: int = param(50, ge=1)
    force_coop: bool = False
    min_player_level: int | Sequence[int] = param(1, ge=1)
    max_player_level: int | Sequence[int] = param(2, ge=1)
    min_food_level: int | Sequence[int] = param(1, ge=1)
    max_food_level: int | Sequence[int] | None = param(None, ge=1)
    normalize_reward: bool = True
    grid_observation: bool = False
    observe_agent_levels: bool = True
    penalty: float = param(0.0, ge=0)

    def __post_init__(self) -> None:
        super().__post_init__()
        rows, cols = self.shape
        if self.players > rows * cols:
            raise ValueError(f"lbf: {self.players} players do not fit on a {rows}x{cols} field")
        pmin, pmax = self.player_level_bounds
        for i, (lo, hi) in enumerate(zip(pmin, pmax, strict=True)):
            if lo > hi:
                raise ValueError(f"lbf: min_player_level {lo} > max_player_level {hi} for player {i}")
        fmin, fmax = self.food_level_bounds
        if fmax is not None:
            for i, (lo, hi) in enumerate(zip(fmin, fmax, strict=True)):
                if lo > hi:
                    raise ValueError(f"lbf: min_food_level {lo} > max_food_level {hi} for food {i}")
        elif not self.force_coop and max(fmin) > sum(sorted(pmin)[:3]):
            raise ValueError(
                f"lbf: min_food_level {max(fmin)} can exceed the food's maximum level, the sum of the three "
                f"lowest player levels drawn (as low as {sum(sorted(pmin)[:3])} with min_player_level "
                f"{self.min_player_level!r}); give max_food_level, or raise min_player_level"
            )

    @property
    def shape(self) -> tuple[int, int]:
        size = self.field_size
        return (size, size) if isinstance(size, int) else size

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

"""Spawning an LBF episode: players, their levels, the food and its levels.

The draws replay the original ``lbforaging`` v3 reset call for call (through
:class:`~troupe_envs._utils.draws.Draws`, which gives exactly what the numpy
calls would), so the same seed gives the original's start.  Each copy of a
batch spawns from its own generator.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from troupe_envs._utils.draws import Draws
from troupe_envs.lbf.config import LBFConfig

_SPAWN_ATTEMPTS = 1000
# food blocks its 3x3 block and the cells two away on its row and column (the relation is symmetric)
_BLOCKED_AROUND = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)] + [(-2, 0), (2, 0), (0, -2), (0, 2)]


class Spawn(NamedTuple):
    """One episode's start: player cells and levels, and the food as sorted cells and their levels."""

    cells: list[int]
    levels: list[int]
    food_cells: list[int]
    food_levels: list[int]


class Spawner:
    """Draws the start of an episode for a config: ``spawner(rng)``."""

    def __init__(self, config: LBFConfig) -> None:
        self.rows, self.cols = config.shape
        self.n = config.players
        self.count = config.max_num_food
        self.force_coop = config.force_coop
        self._pmin, self._pmax = config.player_level_bounds
        self._fmin, self._fmax = config.food_level_bounds
        rows, cols = self.rows, self.cols
        #: the cells a food at each cell blocks for the next ones
        self._blocks = [
            [(r + dr) * cols + c + dc for dr, dc in _BLOCKED_AROUND if 0 <= r + dr < rows and 0 <= c + dc < cols]
            for r in range(rows)
            for c in range(cols)
        ]

    def __call__(self, rng: np.random.Generator) -> Spawn:
        with Draws(rng) as draw:
            cells, levels = self._players(draw)
            food = self._food(draw, cells, levels)
        food.sort()
        return Spawn(cells, levels, [cell for cell, _ in food], [level for _, level in food])

    def _players(self, draw: Draws) -> tuple[list[int], list[int]]:
        rows, cols, integers = self.rows, self.cols, draw.integers
        perm = draw.permutation(self.n)
        cells: list[int] = []
        levels: list[int] = []
        for i in range(self.n):
            for _ in range(_SPAWN_ATTEMPTS):
                cell = integers(0, rows) * cols
                cell += integers(0, cols)
                if cell not in cells:
                    cells.append(cell)
                    levels.append(integers(self._pmin[perm[i]], self._pmax[perm[i]] + 1))
                    break
            else:  # pragma: no cover - config validation leaves room for every player
                raise RuntimeError("could not place every player; use a larger field")
        return cells, levels

    def _food(self, draw: Draws, players: list[int], levels: list[int]) -> list[tuple[int, int]]:
        rows, cols, count = self.rows, self.cols, self.count
        fmax = (sum(sorted(levels)[:3]),) * count if self._fmax is None else self._fmax
        fmin = fmax if self.force_coop else self._fmin
        perm = draw.permutation(count)
        blocked = [False] * (rows * cols)
        for cell in players:
            blocked[cell] = True
        blocks, integers = self._blocks, draw.integers
        food: list[tuple[int, int]] = []
        attempts = 0
        while len(food) < count and attempts < _SPAWN_ATTEMPTS:
            attempts += 1
            cell = integers(1, rows - 1) * cols
            cell += integers(1, cols - 1)
            if blocked[cell]:
                continue
            lo, hi = fmin[perm[len(food)]], fmax[perm[len(food)]]
            food.append((cell, lo if lo == hi else integers(lo, hi + 1)))
            for other in blocks[cell]:
                blocked[other] = True
        return food

"""Spawning an LBF episode: players, their levels, the food and its levels.

The draws replay the original ``lbforaging`` v3 reset call for call (through
:class:`~troupe_envs._utils.draws.Draws`, which gives exactly what the numpy
calls would), so the same seed gives the original's start.  Each copy of a
batch spawns from its own generator.

A vector env resets a few dozen copies a step; a Python loop per copy made
those resets most of the step's time at thousands of copies.  From
``_BATCH_FROM`` copies on, :meth:`Spawner.many` runs the same draws with numpy
across the copies (:class:`~troupe_envs._utils.draws.BatchDraws`, each copy
still on its own generator and word cursor), one round per placement attempt;
below it, a round's numpy calls cost more than the loop.  Both give the same
spawns, draw for draw (``tests/test_lbf_spawn.py``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from troupe_envs._utils.draws import BatchDraws, Draws
from troupe_envs.lbf.config import LBFConfig

_SPAWN_ATTEMPTS = 1000
_BATCH_FROM = 128  # copies resetting at once from which the numpy rounds beat the loop per copy
# food blocks its 3x3 block and the cells two away on its row and column (the relation is symmetric)
_BLOCKED_AROUND = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)] + [(-2, 0), (2, 0), (0, -2), (0, 2)]


class Spawn(NamedTuple):
    """One episode's start: player cells and levels, and the food as sorted cells and their levels."""

    cells: list[int]
    levels: list[int]
    food_cells: list[int]
    food_levels: list[int]


class Spawns(NamedTuple):
    """The starts of many episodes as arrays: ``[E, n]`` player cells and levels, ``[E, slots]`` food.

    Food cells are sorted per copy and padded with ``rows * cols`` ("nowhere"), whose level is 0.
    """

    cells: np.ndarray
    levels: np.ndarray
    food_cells: np.ndarray
    food_levels: np.ndarray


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
        #: words to read ahead for a spawn: the two orders, a cell and a level per player and food, retries
        self._words = 10 * (self.n + self.count)
        width = max(map(len, self._blocks))  # the same as an array, padded with a column past the field
        self._block_array = np.array([b + [rows * cols] * (width - len(b)) for b in self._blocks], np.int64)

    def __call__(self, rng: np.random.Generator) -> Spawn:
        with Draws(rng) as draw:
            cells, levels = self._players(draw)
            food = self._food(draw, cells, levels)
        food.sort()
        return Spawn(cells, levels, [cell for cell, _ in food], [level for _, level in food])

    def many(self, rngs: list[np.random.Generator]) -> Spawns:
        """One start per generator, as arrays; ``many([rng])`` spawns what ``spawner(rng)`` does."""
        if len(rngs) >= _BATCH_FROM:
            with BatchDraws(rngs, self._words) as draw:
                copies = np.arange(len(rngs))
                cells, levels = self._players_batch(draw, copies)
                food_cells, food_levels = self._food_batch(draw, copies, cells, levels)
            order = np.argsort(food_cells, axis=1)
            return Spawns(
                cells, levels, np.take_along_axis(food_cells, order, 1), np.take_along_axis(food_levels, order, 1)
            )
        spawns = [self(rng) for rng in rngs]
        food_cells = np.full((len(spawns), self.count), self.rows * self.cols, np.int64)
        food_levels = np.zeros((len(spawns), self.count), np.int64)
        for k, spawn in enumerate(spawns):
            food_cells[k, : len(spawn.food_cells)] = spawn.food_cells
            food_levels[k, : len(spawn.food_levels)] = spawn.food_levels
        cells = np.array([s.cells for s in spawns], np.int64).reshape(-1, self.n)
        return Spawns(
            cells, np.array([s.levels for s in spawns], np.int64).reshape(-1, self.n), food_cells, food_levels
        )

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

    # --------------------------------------------------- the same draws across copies
    def _players_batch(self, draw: BatchDraws, copies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows, cols = self.rows, self.cols
        perm = draw.permutation(copies, self.n)
        pmin, pmax = np.array(self._pmin, np.int64), np.array(self._pmax, np.int64)
        cells = np.full((len(copies), self.n), -1, np.int64)
        levels = np.zeros((len(copies), self.n), np.int64)
        for i in range(self.n):
            todo = copies
            for _ in range(_SPAWN_ATTEMPTS):
                cell = draw.integers(todo, 0, rows) * cols
                cell += draw.integers(todo, 0, cols)
                free = ~(cells[todo, :i] == cell[:, None]).any(axis=1)
                placed = todo[free]
                cells[placed, i] = cell[free]
                kind = perm[placed, i]
                levels[placed, i] = draw.integers(placed, pmin[kind], pmax[kind] + 1)
                todo = todo[~free]
                if not len(todo):
                    break
            else:  # pragma: no cover - config validation leaves room for every player
                raise RuntimeError("could not place every player; use a larger field")
        return cells, levels

    def _food_batch(
        self, draw: BatchDraws, copies: np.ndarray, players: np.ndarray, levels: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        rows, cols, count, size = self.rows, self.cols, self.count, len(copies)
        if self._fmax is None:
            fmax = np.repeat(np.sort(levels, axis=1)[:, :3].sum(axis=1, keepdims=True), count, axis=1)
        else:
            fmax = np.broadcast_to(np.array(self._fmax, np.int64), (size, count))
        fmin = fmax if self.force_coop else np.broadcast_to(np.array(self._fmin, np.int64), (size, count))
        perm = draw.permutation(copies, count)
        blocked = np.zeros((size, rows * cols + 1), bool)  # the last column takes the padding of the blocks
        blocked[copies[:, None], players] = True
        food_cells = np.full((size, count), rows * cols, np.int64)
        food_levels = np.zeros((size, count), np.int64)
        placed = np.zeros(size, np.int64)
        todo = copies if count else copies[:0]
        for _ in range(_SPAWN_ATTEMPTS):
            if not len(todo):
                break
            cell = draw.integers(todo, 1, rows - 1) * cols
            cell += draw.integers(todo, 1, cols - 1)
            free = ~blocked[todo, cell]
            into, cell = todo[free], cell[free]
            slot = placed[into]
            kind = perm[into, slot]
            food_cells[into, slot] = cell
            food_levels[into, slot] = draw.integers(into, fmin[into, kind], fmax[into, kind] + 1)
            blocked[into[:, None], self._block_array[cell]] = True
            placed[into] += 1
            todo = todo[placed[todo] < count]
        return food_cells, food_levels

"""The rules of Level-Based Foraging: spawning, movement, loading, rewards.

State lives in small flat Python lists (player rows/cols/levels and a flat
food field): with a handful of agents and food items, scalar Python beats
numpy's per-call overhead.  The random draws replay the original
``lbforaging`` v3 game call for call, so the same seed gives the same start.
"""

from __future__ import annotations

import numpy as np

from troupe_envs.lbf.config import LBFConfig

NONE, NORTH, SOUTH, WEST, EAST, LOAD = range(6)
ACTION_NAMES = ("NONE", "NORTH", "SOUTH", "WEST", "EAST", "LOAD")
_SPAWN_ATTEMPTS = 1000


class ForagingGame:
    """One LBF game: ``reset(rng)`` spawns, ``step(actions)`` applies the rules."""

    def __init__(self, config: LBFConfig) -> None:
        self.config = config
        self.rows, self.cols = config.shape
        self.n = config.players
        self._pmin, self._pmax = config.player_level_bounds
        self._fmin, self._fmax = config.food_level_bounds
        self.pos_r: list[int] = [0] * self.n
        self.pos_c: list[int] = [0] * self.n
        self.levels: list[int] = [0] * self.n
        self.field: list[int] = [0] * (self.rows * self.cols)
        self.food_cells: list[int] = []  # alive food, flat index, row-major order
        self.spawned_cells: tuple[int, ...] = ()  # every food of this episode, row-major
        self.food_spawned = 0
        self.current_step = 0
        self.valid: list[int] = [1] * self.n  # bit a set <=> action a is legal now
        self._block_offsets = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)] + [(-2, 0), (2, 0), (0, -2), (0, 2)]

    # ------------------------------------------------------------------ reset
    def reset(self, rng: np.random.Generator) -> None:
        self.field = [0] * (self.rows * self.cols)
        self._spawn_players(rng)
        self._spawn_food(rng)
        self.current_step = 0
        self._update_valid()

    def _spawn_players(self, rng: np.random.Generator) -> None:
        perm = rng.permutation(self.n).tolist()
        pmin = [self._pmin[k] for k in perm]
        pmax = [self._pmax[k] for k in perm]
        occupied: set[tuple[int, int]] = set()
        for i in range(self.n):
            for _ in range(_SPAWN_ATTEMPTS):
                r = int(rng.integers(0, self.rows))
                c = int(rng.integers(0, self.cols))
                if (r, c) not in occupied:
                    occupied.add((r, c))
                    self.pos_r[i], self.pos_c[i] = r, c
                    self.levels[i] = int(rng.integers(pmin[i], pmax[i] + 1))
                    break
            else:  # pragma: no cover - config validation leaves room for every player
                raise RuntimeError("could not place every player; use a larger field")

    def _spawn_food(self, rng: np.random.Generator) -> None:
        count = self.config.max_num_food
        fmax = (sum(sorted(self.levels)[:3]),) * count if self._fmax is None else self._fmax
        fmin = fmax if self.config.force_coop else self._fmin
        perm = rng.permutation(count).tolist()
        fmin = [fmin[k] for k in perm]
        fmax = [fmax[k] for k in perm]
        rows, cols, field = self.rows, self.cols, self.field
        # A cell is blocked when food lies in its 3x3 block or two cells away on
        # its row or column; the relation is symmetric, so each new food
        # blocks that pattern around itself.
        blocked = [False] * (rows * cols)
        for r, c in zip(self.pos_r, self.pos_c, strict=True):
            blocked[r * cols + c] = True
        cells = []
        attempts = 0
        while len(cells) < count and attempts < _SPAWN_ATTEMPTS:
            attempts += 1
            r = int(rng.integers(1, rows - 1))
            c = int(rng.integers(1, cols - 1))
            cell = r * cols + c
            if blocked[cell]:
                continue
            lo, hi = fmin[len(cells)], fmax[len(cells)]
            field[cell] = lo if lo == hi else int(rng.integers(lo, hi + 1))
            cells.append(cell)
            for rr, cc in self._block_offsets:
                rr += r
                cc += c
                if 0 <= rr < rows and 0 <= cc < cols:
                    blocked[rr * cols + cc] = True
        cells.sort()
        self.food_cells = cells
        self.spawned_cells = tuple(cells)
        self.food_spawned = sum(field[cell] for cell in cells)

    def set_state(
        self,
        players: list[tuple[int, int, int]],
        food: dict[tuple[int, int], int],
        current_step: int = 0,
        food_spawned: int | None = None,
    ) -> None:
        """Place every player as ``(row, col, level)`` and the food as ``{(row, col): level}``.

        For tests, curricula and hand-made scenarios.  ``food_spawned`` (the
        normaliser of the rewards) defaults to the sum of the given food levels.
        """
        if len(players) != self.n:
            raise ValueError(f"expected {self.n} players as (row, col, level), got {len(players)}")
        cells = []
        field = [0] * (self.rows * self.cols)
        for (r, c), level in food.items():
            self._check_cell(r, c, "food")
            if level < 1:
                raise ValueError(f"food level at {(r, c)} must be >= 1, got {level}")
            field[r * self.cols + c] = int(level)
            cells.append(r * self.cols + c)
        for i, (r, c, level) in enumerate(players):
            self._check_cell(r, c, f"player {i}")
            if field[r * self.cols + c]:
                raise ValueError(f"player {i} at {(r, c)} stands on food; players and food need separate cells")
            if level < 1:
                raise ValueError(f"player {i} level must be >= 1, got {level}")
            self.pos_r[i], self.pos_c[i], self.levels[i] = int(r), int(c), int(level)
        cells.sort()
        self.field = field
        self.food_cells = cells
        self.spawned_cells = tuple(cells)
        self.food_spawned = sum(food.values()) if food_spawned is None else food_spawned
        self.current_step = current_step
        self._update_valid()

    def _check_cell(self, r: int, c: int, what: str) -> None:
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            raise ValueError(f"{what} at {(r, c)} is off the {self.rows}x{self.cols} field")

    # ------------------------------------------------------------------- step
    def step(self, actions: list[int]) -> list[float]:
        """Apply one joint action (ints in 0..5) and return each player's reward.

        Actions the rules forbid this step (moving off the grid or onto food,
        loading with no adjacent food) become NONE, judged on the state
        before anyone moves.
        """
        self.current_step += 1
        cols = self.cols
        pos_r, pos_c, valid = self.pos_r, self.pos_c, self.valid
        n = self.n
        targets = [0] * n
        claims: dict[int, int] = {}
        loaders = []
        for i in range(n):
            a = actions[i]
            if not (valid[i] >> a) & 1:
                a = NONE
            cell = pos_r[i] * cols + pos_c[i]
            if a == NORTH:
                cell -= cols
            elif a == SOUTH:
                cell += cols
            elif a == WEST:
                cell -= 1
            elif a == EAST:
                cell += 1
            elif a == LOAD:
                loaders.append(i)
            targets[i] = cell
            claims[cell] = claims.get(cell, 0) + 1
        # A cell claimed by two or more players (staying players claim their
        # own cell) stops all of them; everyone else moves simultaneously.
        for i in range(n):
            if claims[targets[i]] == 1:
                pos_r[i], pos_c[i] = divmod(targets[i], cols)

        rewards = [0.0] * n
        if loaders:
            self._load(loaders, rewards)
        self._update_valid()
        return rewards

    def _load(self, loaders: list[int], rewards: list[float]) -> None:
        cols, field = self.cols, self.field
        pos_r, pos_c, levels = self.pos_r, self.pos_c, self.levels
        pending = set(loaders)
        for i in loaders:  # the original pops an unordered set; we go by agent index
            if i not in pending:
                continue
            food = self._adjacent_food_cell(pos_r[i], pos_c[i])
            fr, fc = divmod(food, cols)
            group = [
                j for j in range(self.n) if (j in pending or j == i) and abs(pos_r[j] - fr) + abs(pos_c[j] - fc) == 1
            ]
            pending.difference_update(group)
            group_level = sum(levels[j] for j in group)
            food_level = field[food]
            if group_level < food_level:
                for j in group:
                    rewards[j] -= self.config.penalty
                continue
            for j in group:
                reward = float(levels[j] * food_level)
                if self.config.normalize_reward:
                    reward /= float(group_level * self.food_spawned)
                rewards[j] = reward
            field[food] = 0
            self.food_cells.remove(food)

    def _adjacent_food_cell(self, r: int, c: int) -> int:
        """The first food next to (r, c) in the order north, south, west, east."""
        rows, cols, field = self.rows, self.cols, self.field
        cell = r * cols + c
        if r > 0 and field[cell - cols]:
            return cell - cols
        if r < rows - 1 and field[cell + cols]:
            return cell + cols
        if c > 0 and field[cell - 1]:
            return cell - 1
        return cell + 1

    def _update_valid(self) -> None:
        rows, cols, field = self.rows, self.cols, self.field
        valid = self.valid
        for i in range(self.n):
            r, c = self.pos_r[i], self.pos_c[i]
            cell = r * cols + c
            bits = 1  # NONE
            food = False
            if r > 0:
                if field[cell - cols]:
                    food = True
                else:
                    bits |= 1 << NORTH
            if r < rows - 1:
                if field[cell + cols]:
                    food = True
                else:
                    bits |= 1 << SOUTH
            if c > 0:
                if field[cell - 1]:
                    food = True
                else:
                    bits |= 1 << WEST
            if c < cols - 1:
                if field[cell + 1]:
                    food = True
                else:
                    bits |= 1 << EAST
            if food:
                bits |= 1 << LOAD
            valid[i] = bits

"""What LBF agents see: vector and grid observations, the global state, masks.

Vector layout (per agent, as the original): ``max_num_food x (row, col, level)``
for the food inside the sight window in row-major order, padded with
``(-1, -1, 0)``; then ``players x (row, col, level)``, the observing agent
first and the others in index order, unseen ones padded with ``(-1, -1, 0)``.
Coordinates are relative to the top-left corner of the sight window clipped
to the field, so with full sight they are absolute.  Like the original, an
agent is visible when its offset from that corner is within ``0..2*sight`` on
both axes, which near the top or left border reaches past the window that
bounds food.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.game import ForagingGame

MASKS = tuple(np.array([(bits >> a) & 1 for a in range(6)], dtype=np.int8) for bits in range(64))


def observation_space(config: LBFConfig) -> spaces.Box:
    rows, cols = config.shape
    fmax = config.max_food_level_value
    if config.grid_observation:
        side = 2 * config.view + 1
        agent_high = config.max_player_level_value if config.observe_agent_levels else 1
        high = np.stack(
            [
                np.full((side, side), agent_high, np.float32),
                np.full((side, side), fmax, np.float32),
                np.ones((side, side), np.float32),
            ]
        )
        return spaces.Box(np.zeros_like(high), high, dtype=np.float32)
    per_agent = 3 if config.observe_agent_levels else 2
    low = [-1, -1, 0] * config.max_num_food + [-1, -1, 0][:per_agent] * config.players
    high = [rows - 1, cols - 1, fmax] * config.max_num_food + [
        rows - 1,
        cols - 1,
        config.max_player_level_value,
    ][:per_agent] * config.players
    return spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)


def state_space(config: LBFConfig) -> spaces.Box:
    """Every food slot of the episode then every agent, as absolute (row, col, level)."""
    rows, cols = config.shape
    fmax = config.max_food_level_value
    pmax = config.max_player_level_value
    low = [-1, -1, 0] * (config.max_num_food + config.players)
    high = [rows - 1, cols - 1, fmax] * config.max_num_food + [rows - 1, cols - 1, pmax] * config.players
    return spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)


class ObservationBuilder:
    """Builds every agent's observation from a :class:`ForagingGame` each step."""

    def __init__(self, config: LBFConfig) -> None:
        self.config = config
        self.sight = config.view
        rows, cols = config.shape
        self.full_view = self.sight >= max(rows, cols) - 1
        self.per_agent = 3 if config.observe_agent_levels else 2
        n_food = config.max_num_food
        self._food_pad = [[-1, -1, 0] * (n_food - k) for k in range(n_food + 1)]
        self._agents_offset = 3 * n_food
        self._template = [-1, -1, 0] * n_food + [-1, -1, 0][: self.per_agent] * config.players
        n = config.players
        self._orders = [[i, *(j for j in range(n) if j != i)] for i in range(n)]
        s = self.sight
        # sight window [r0, r1) x [c0, c1) of an agent at each flat cell, clipped to the field
        self._windows = [
            (max(r - s, 0), min(r + s + 1, rows), max(c - s, 0), min(c + s + 1, cols))
            for r in range(rows)
            for c in range(cols)
        ]
        # with full view, agent i's observation is the shared vector with the agents reordered
        food_len, k = 3 * n_food, self.per_agent
        self._full_view_index = np.array(
            [list(range(food_len)) + [food_len + k * j + d for j in order for d in range(k)] for order in self._orders]
        )

    def __call__(self, game: ForagingGame) -> np.ndarray:
        """All observations stacked on a leading agent axis (a fresh array)."""
        if self.config.grid_observation:
            return self._grid(game)
        return self._vector(game)

    def _vector(self, game: ForagingGame) -> np.ndarray:
        cols, field = game.cols, game.field
        pos_r, pos_c, levels = game.pos_r, game.pos_c, game.levels
        per_agent = self.per_agent
        if self.full_view:
            # Everyone sees the same values; only the order of the agents differs.
            values = []
            for cell in game.food_cells:
                values += (cell // cols, cell % cols, field[cell])
            values += self._food_pad[len(game.food_cells)]
            for j in range(game.n):
                values += (pos_r[j], pos_c[j], levels[j]) if per_agent == 3 else (pos_r[j], pos_c[j])
            return np.array(values, dtype=np.float32)[self._full_view_index]
        foods = [(cell // cols, cell % cols, field[cell]) for cell in game.food_cells]
        template, windows, agents_at = self._template, self._windows, self._agents_offset
        span = 2 * self.sight
        rows_out = []
        for i, order in enumerate(self._orders):
            r0, r1, c0, c1 = windows[pos_r[i] * cols + pos_c[i]]
            values = template[:]
            k = 0
            for fr, fc, lv in foods:
                if r0 <= fr < r1 and c0 <= fc < c1:
                    values[k] = fr - r0
                    values[k + 1] = fc - c0
                    values[k + 2] = lv
                    k += 3
            k = agents_at
            for j in order:  # the observer first: always inside its own window
                dr = pos_r[j] - r0
                if 0 <= dr <= span:
                    dc = pos_c[j] - c0
                    if 0 <= dc <= span:
                        values[k] = dr
                        values[k + 1] = dc
                        if per_agent == 3:
                            values[k + 2] = levels[j]
                        k += per_agent
            rows_out.append(values)
        return np.array(rows_out, dtype=np.float32)

    def _grid(self, game: ForagingGame) -> np.ndarray:
        s = self.sight
        rows, cols = game.rows, game.cols
        layers = np.zeros((3, rows + 2 * s, cols + 2 * s), dtype=np.float32)
        field = np.array(game.field, dtype=np.float32).reshape(rows, cols)
        layers[1, s : s + rows, s : s + cols] = field
        layers[2, s : s + rows, s : s + cols] = field == 0
        pr = np.array(game.pos_r) + s
        pc = np.array(game.pos_c) + s
        layers[0, pr, pc] = game.levels if self.per_agent == 3 else 1
        layers[2, pr, pc] = 0.0
        side = 2 * s + 1
        return np.stack([layers[:, r : r + side, c : c + side] for r, c in zip(game.pos_r, game.pos_c, strict=True)])


def global_state(game: ForagingGame) -> np.ndarray:
    cols, field = game.cols, game.field
    values: list[int] = []
    for cell in game.spawned_cells:
        level = field[cell]
        values += (cell // cols, cell % cols, level) if level else (-1, -1, 0)
    values += [-1, -1, 0] * (game.config.max_num_food - len(game.spawned_cells))
    for r, c, lv in zip(game.pos_r, game.pos_c, game.levels, strict=True):
        values += (r, c, lv)
    return np.array(values, dtype=np.float32)

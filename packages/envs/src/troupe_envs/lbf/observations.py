"""What LBF agents see: vector and grid observations, the global state, masks, for a batch of copies.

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

from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces

from troupe_envs.lbf.config import LBFConfig

if TYPE_CHECKING:
    from troupe_envs._utils.batched import Envs
    from troupe_envs.lbf.game import ForagingGame

#: the action mask of an agent whose legal-action bits are ``bits``, at row ``6 * bits`` (the game's ``legal``)
MASKS = np.repeat(np.array([[(bits >> a) & 1 for a in range(6)] for bits in range(64)], dtype=np.int8), 6, axis=0)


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


class Observer:
    """Every agent's observation of the copies ``envs`` of a game: ``observer(game, envs)``.

    Both read the game's ``entities``, every food slot's and agent's (row,
    col, level).  With full sight an observation is a fixed reordering of
    them (the food still there first, the observer first among the agents),
    kept per copy in ``game.view_order`` and updated when food goes.  With
    partial sight each step sorts what each agent sees: keys list the food
    seen, the food padding, the agents seen (in the observer's order) and the
    agent padding, and the sorted keys pick the rows.
    """

    def __init__(self, config: LBFConfig) -> None:
        self.config = config
        self.sight = s = config.view
        rows, cols = config.shape
        self.full_view = s >= max(rows, cols) - 1
        n, food = config.players, config.max_num_food
        width = food + n
        order = np.array([[i, *(j for j in range(n) if j != i)] for i in range(n)])  # self first
        # the columns kept: all, or all but the agents' levels
        keep = [k for k in range(3 * width) if config.observe_agent_levels or k < 3 * food or k % 3 != 2]
        self._kept = np.array(keep)
        self._keep = None if len(keep) == 3 * width else self._kept
        # full sight: the entity columns of each observer's agents, itself first
        self._agent_part = (3 * (food + order)[..., None] + np.arange(3)).reshape(n, 3 * n)
        # partial sight: per cell, the centre each entity must be within `sight` of to be seen (rows and
        # cols interleaved): the cell itself for food, the middle of the (clipped) window for agents
        r, c = np.divmod(np.arange(rows * cols), cols)
        corner = np.stack([np.maximum(r - s, 0), np.maximum(c - s, 0)], axis=1)
        centres = [np.repeat(np.stack([r, c], 1)[:, None], food, 1), np.repeat(corner[:, None] + s, n, 1)]
        self._centres = np.concatenate(centres, axis=1).reshape(rows * cols, 2 * width).astype(np.float32)
        # what is subtracted from each entity's (row, col, level) seen from a cell: the window's corner
        self._corner = np.tile(np.concatenate([corner, np.zeros((rows * cols, 1), np.int64)], 1), width)
        self._corner = self._corner.astype(np.float32)
        # keys: food j -> j (hidden: food), agent at rank m of the observer's order -> food + 1 + m (hidden:
        # food + 1 + n); sorted, they list what an observer sees in its order, each part padded
        rank = np.argsort(order, axis=1)
        key_type = np.int8 if width + 2 < 128 else np.int32
        self._key_seen = np.concatenate([np.broadcast_to(np.arange(food), (n, food)), food + 1 + rank], 1)
        self._key_seen = self._key_seen.astype(key_type)
        self._key_hidden = np.array([food] * food + [food + 1 + n] * n, key_type)
        self._key_gap = self._key_seen - self._key_hidden
        # the entity row behind observer i's key k, at i * (width + 2) + k: a padding picks the row after them
        entity_of_key = np.full((n, width + 2), width)
        entity_of_key[:, :food] = np.arange(food)
        entity_of_key[:, food + 1 : food + 1 + n] = food + order
        self._entity_of_key = entity_of_key.ravel()
        self._observer_keys = (np.arange(n) * (width + 2))[:, None]
        self._real = np.ones((width + 2, 3), np.float32)  # 0 for the paddings: their rows are not shifted
        self._real[[food, width + 1]] = 0
        self._copy_size = 3 * (width + 1)  # the entries of one copy's entities, the padding row included
        # grid: the window offsets in the field padded by the sight radius
        self._padded = (rows + 2 * s, cols + 2 * s)
        side = 2 * s + 1
        self._window = (np.arange(side)[:, None] * self._padded[1] + np.arange(side)).ravel()

    def view_order(self, num_envs: int) -> np.ndarray | None:
        """With full sight, ``[num_envs, agents, observation size]``: the entries of all copies' flattened
        entities that make each agent's observation: the food part (set by :meth:`food_order` when the
        food changes), then the agents, the observer first; None with partial sight."""
        if not self.full_view or self.config.grid_observation:
            return None
        n, width = self.config.players, 3 * (self.config.max_num_food + self.config.players)
        order = np.zeros((num_envs, n, width), np.int64)
        order[:, :, 3 * self.config.max_num_food :] = self._agent_part
        order += (np.arange(num_envs) * self._copy_size)[:, None, None]
        return order[..., self._kept]

    def food_order(self, envs: np.ndarray, alive: np.ndarray) -> np.ndarray:
        """``[copies, 1, 3 * food]``: the food part of :meth:`view_order` of copies ``envs`` given which food
        slots are still there (``[copies, food]``): those first, in their row-major order, then the empty ones."""
        slots = np.argsort(~alive, axis=1, kind="stable")
        entries = 3 * slots[..., None] + np.arange(3) + (envs * self._copy_size)[:, None, None]
        return entries.reshape(len(alive), 1, 3 * alive.shape[1])

    def __call__(self, game: ForagingGame, envs: Envs) -> np.ndarray:
        """``[copies, agents, ...]`` float32, a fresh array."""
        if self.config.grid_observation:
            return self._grid(game, envs)
        if self.full_view:
            return game.entities.reshape(-1).take(game.view_order[envs])
        entities = game.entities[envs]  # [copies, entities + the padding row, 3]
        copies, n = len(entities), self.config.players
        width = n + self.config.max_num_food
        pos = game.pos[envs]
        where = entities[:, :width, :2].reshape(copies, 1, 2 * width)
        near = (np.abs(where - self._centres.take(pos, axis=0)) <= self.sight).reshape(copies, n, width, 2)
        # within sight, and food still there (agents' levels are >= 1)
        seen = near[..., 0] & near[..., 1] & (entities[:, None, :width, 2] > 0)
        keys = seen.view(np.int8) * self._key_gap + self._key_hidden  # the key seen or the key hidden
        keys.sort(axis=2)
        rows = self._entity_of_key.take(keys + self._observer_keys)
        rows += (np.arange(copies) * (width + 1))[:, None, None]
        out = entities.reshape(-1, 3).take(rows, axis=0).reshape(copies, n, 3 * width)
        shift = self._corner.take(pos, axis=0)
        shift *= self._real.take(keys, axis=0).reshape(copies, n, 3 * width)
        out -= shift
        return out if self._keep is None else out[..., self._keep]

    def _grid(self, game: ForagingGame, envs: Envs) -> np.ndarray:
        s = self.sight
        rows, cols = game.rows, game.cols
        height, width = self._padded
        field = game.field[envs, : game.cells].reshape(-1, rows, cols).astype(np.float32)
        copies = len(field)
        layers = np.zeros((copies, 3, height, width), np.float32)
        layers[:, 1, s : s + rows, s : s + cols] = field
        layers[:, 2, s : s + rows, s : s + cols] = field == 0
        r, c = np.divmod(game.pos[envs], cols)
        at = np.arange(copies)[:, None]
        layers[at, 0, r + s, c + s] = game.levels[envs] if self.config.observe_agent_levels else 1
        layers[at, 2, r + s, c + s] = 0.0
        # the window of an agent at (r, c) starts at (r, c) of the padded field
        corner = (r * width + c)[:, :, None, None] + self._window
        flat = corner + (np.arange(copies)[:, None, None, None] * 3 + np.arange(3)[:, None]) * (height * width)
        side = 2 * s + 1
        return layers.reshape(-1)[flat].reshape(copies, self.config.players, 3, side, side)

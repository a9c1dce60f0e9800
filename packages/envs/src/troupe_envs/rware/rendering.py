"""Drawing a warehouse as an RGB frame, with numpy only."""

from __future__ import annotations

import numpy as np

from troupe_envs._utils.raster import fill_circle, fill_rect
from troupe_envs.rware.game import DOWN, LEFT_DIR, RIGHT_DIR, UP
from troupe_envs.rware.view import GameCopy

CELL = 30
BACKGROUND = (250, 250, 250)
GRID = (200, 200, 200)
GOAL = (60, 60, 60)
SHELF = (72, 61, 139)
REQUESTED = (0, 150, 136)
AGENT = (245, 130, 32)
AGENT_LOADED = (220, 40, 40)
HEADING = (30, 30, 30)
_STEP = {UP: (-1, 0), DOWN: (1, 0), LEFT_DIR: (0, -1), RIGHT_DIR: (0, 1)}


def render_rgb(game: GameCopy) -> np.ndarray:
    """Shelves (teal when requested), goals (dark), robots (orange, red when loaded) with a heading mark."""
    rows, cols = game.rows, game.cols
    img = np.empty((rows * CELL + 1, cols * CELL + 1, 3), np.uint8)
    img[:] = BACKGROUND
    for gx, gy in game.layout.goals:
        fill_rect(img, gy * CELL, gx * CELL, (gy + 1) * CELL, (gx + 1) * CELL, GOAL)
    img[::CELL, :] = GRID
    img[:, ::CELL] = GRID
    pad = CELL // 8
    requested, carrying, headings = game.requested, game.carrying, game.dir  # each read once: they are copies
    for s, cell in enumerate(game.shelf_cell):
        y, x = divmod(cell, cols)
        color = REQUESTED if requested[s] else SHELF
        fill_rect(img, y * CELL + pad, x * CELL + pad, (y + 1) * CELL - pad + 1, (x + 1) * CELL - pad + 1, color)
    for i, cell in enumerate(game.cell):
        y, x = divmod(cell, cols)
        cy, cx = (y + 0.5) * CELL, (x + 0.5) * CELL
        fill_circle(img, cy, cx, CELL * 0.33, AGENT_LOADED if carrying[i] >= 0 else AGENT)
        dy, dx = _STEP[headings[i]]
        fill_circle(img, cy + dy * CELL * 0.22, cx + dx * CELL * 0.22, CELL * 0.1, HEADING)
    return img

"""Drawing an LBF game: an RGB frame (no display needed) or ANSI text."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from troupe_envs._utils.raster import draw_text, fill_circle, fill_rect

if TYPE_CHECKING:
    from troupe_envs.lbf.game import GameCopy

CELL = 40
BACKGROUND = (244, 241, 232)
GRID = (190, 184, 170)
FOOD = (196, 64, 52)
AGENT_COLORS = (
    (52, 101, 164),
    (78, 154, 6),
    (117, 80, 123),
    (206, 92, 0),
    (32, 128, 128),
    (143, 89, 2),
    (164, 0, 96),
    (85, 87, 83),
)


def _agent_color(i: int) -> tuple[int, int, int]:
    return AGENT_COLORS[i % len(AGENT_COLORS)]


def render_rgb(game: GameCopy, sight: int, full_view: bool) -> np.ndarray:
    """The field as an ``(rows*CELL+1, cols*CELL+1, 3)`` uint8 frame.

    Food is red with its level; agents are coloured discs with their level;
    with partial observability each agent's sight window is tinted.
    """
    rows, cols = game.rows, game.cols
    img = np.empty((rows * CELL + 1, cols * CELL + 1, 3), np.uint8)
    img[:] = BACKGROUND
    if not full_view:
        tint = np.zeros(img.shape, np.float32)
        for i in range(game.n):
            r, c = game.pos_r[i], game.pos_c[i]
            y0, x0 = max(r - sight, 0) * CELL, max(c - sight, 0) * CELL
            y1, x1 = min(r + sight + 1, rows) * CELL, min(c + sight + 1, cols) * CELL
            tint[y0:y1, x0:x1] += 0.18 * (np.array(_agent_color(i), np.float32) - 255.0)
        img[:] = np.clip(img.astype(np.float32) + tint, 0, 255).astype(np.uint8)
    img[::CELL, :] = GRID
    img[:, ::CELL] = GRID
    scale = max(CELL // 12, 1)
    for cell in game.food_cells:
        r, c = divmod(cell, cols)
        pad = CELL // 6
        fill_rect(img, r * CELL + pad, c * CELL + pad, (r + 1) * CELL - pad + 1, (c + 1) * CELL - pad + 1, FOOD)
        draw_text(img, str(game.field[cell]), (r + 0.5) * CELL, (c + 0.5) * CELL, scale, (255, 255, 255))
    for i in range(game.n):
        cy, cx = (game.pos_r[i] + 0.5) * CELL, (game.pos_c[i] + 0.5) * CELL
        fill_circle(img, cy, cx, CELL * 0.4, _agent_color(i))
        draw_text(img, str(game.levels[i]), cy, cx, scale, (255, 255, 255))
    return img


def render_ansi(game: GameCopy, max_cycles: int) -> str:
    """One line per row: ``.`` empty, ``F<level>`` food, ``<agent>:<level>`` agents."""
    cols = game.cols
    cells = [" ." if not v else f"F{v}" for v in game.field]
    labels: dict[int, str] = {}
    for i in range(game.n):
        cell = game.pos_r[i] * cols + game.pos_c[i]
        labels[cell] = labels.get(cell, "") + str(i)
    for cell, who in labels.items():
        cells[cell] = (who if len(who) > 1 else f"A{who}")[:2]
    lines = [f"step {game.current_step}/{max_cycles}"]
    lines += [" ".join(cells[r * cols : (r + 1) * cols]) for r in range(game.rows)]
    lines.append(
        "agents: " + ", ".join(f"{i}@({game.pos_r[i]},{game.pos_c[i]}) level {game.levels[i]}" for i in range(game.n))
    )
    return "\n".join(lines) + "\n"

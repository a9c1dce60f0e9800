"""Drawing a matrix game: the payoff table with the last joint action marked, as an RGB frame or text."""

from __future__ import annotations

import numpy as np

from troupe_envs._utils.raster import draw_text, fill_rect

CELL = 60
BACKGROUND = (244, 241, 232)
GRID = (190, 184, 170)
CHOSEN = (52, 101, 164)
TEXT = (60, 60, 60)


def render_rgb(payoff: np.ndarray, last: np.ndarray) -> np.ndarray:
    """A ``(3*CELL+1, 3*CELL+1, 3)`` uint8 frame: rows are agent_0's actions, columns agent_1's."""
    size = payoff.shape[0] * CELL + 1
    img = np.empty((size, size, 3), np.uint8)
    img[:] = BACKGROUND
    if last[0] >= 0:
        r, c = int(last[0]), int(last[1])
        fill_rect(img, r * CELL, c * CELL, (r + 1) * CELL, (c + 1) * CELL, CHOSEN)
    img[::CELL, :] = GRID
    img[:, ::CELL] = GRID
    for (r, c), value in np.ndenumerate(payoff):
        color = (255, 255, 255) if (r, c) == tuple(last) else TEXT
        draw_text(img, f"{value:g}", (r + 0.5) * CELL, (c + 0.5) * CELL, 3, color)
    return img


def render_ansi(payoff: np.ndarray, last: np.ndarray, step: int, max_cycles: int) -> str:
    """The payoffs, the last joint action in brackets."""
    lines = [f"step {step}/{max_cycles}"]
    for r, row in enumerate(payoff):
        cells = [f"[{v:g}]" if (r, c) == tuple(last) else f" {v:g} " for c, v in enumerate(row)]
        lines.append(" ".join(f"{cell:>6}" for cell in cells))
    return "\n".join(lines) + "\n"

"""Drawing a particle world as an RGB frame, with numpy only."""

from __future__ import annotations

import numpy as np

from troupe_envs._utils.raster import fill_circle
from troupe_envs.mpe.world import World

SIZE = 700
BACKGROUND = (255, 255, 255)
ARENA = (238, 238, 238)


def render_rgb(world: World, colors: list[tuple[float, float, float]]) -> np.ndarray:
    """A ``(700, 700, 3)`` uint8 frame; the view widens when entities leave ``[-1, 1]^2``.

    The grey square is the ``[-1, 1]^2`` arena; landmarks are drawn below agents.
    """
    img = np.empty((SIZE, SIZE, 3), np.uint8)
    img[:] = BACKGROUND
    cam = max(float((np.abs(world.pos) + world.size[:, None]).max()), 1.0) * 1.05
    scale = SIZE / (2 * cam)

    def to_px(p: np.ndarray) -> tuple[float, float]:
        return (cam - p[1]) * scale, (p[0] + cam) * scale  # (row, col), y up

    lo_r, lo_c = to_px(np.array([-1.0, 1.0]))  # top-left corner of the arena
    hi_r, hi_c = to_px(np.array([1.0, -1.0]))
    img[int(lo_r) : int(hi_r), int(lo_c) : int(hi_c)] = ARENA
    order = list(range(world.n_agents, world.n_entities)) + list(range(world.n_agents))
    for e in order:
        r, c = to_px(world.pos[e])
        color = tuple(round(255 * min(max(v, 0.0), 1.0)) for v in colors[e])
        fill_circle(img, r, c, max(world.size[e] * scale, 1.5), color)
    return img

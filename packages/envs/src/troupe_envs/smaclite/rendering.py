"""Drawing a battle: units as discs coloured by team, with health (and shield) bars; walls in grey."""

from __future__ import annotations

import numpy as np

from troupe_envs._utils.raster import draw_text, fill_circle, fill_rect
from troupe_envs.smaclite.game import BattleCopy

SCALE = 16  # pixels per map unit
GROUND = (236, 232, 220)
WALL = (120, 116, 108)
TEAM = ((52, 101, 164), (204, 0, 0))
DEAD = (186, 182, 172)
HEALTH = (78, 154, 6)
SHIELD = (114, 159, 207)
BAR_BACK = (60, 60, 60)


def render_rgb(battle: BattleCopy) -> np.ndarray:
    """One copy's map as an ``(height*16, width*16, 3)`` uint8 frame, north up."""
    spec = battle.spec
    h, w = int(np.ceil(spec.height)) * SCALE, int(np.ceil(spec.width)) * SCALE
    img = np.empty((h, w, 3), np.uint8)
    img[:] = GROUND
    blocked = ~spec.pathable[::-1]
    if blocked.any():
        mask = np.kron(blocked, np.ones((SCALE, SCALE), bool))
        img[mask] = WALL
    order = np.argsort(battle.alive, kind="stable")  # the dead underneath
    for u in order:
        x, y = battle.pos[u]
        cy, cx = h - y * SCALE, x * SCALE
        r = max(battle.radius[u] * SCALE, 2.0)
        alive = battle.alive[u]
        fill_circle(img, cy, cx, r, TEAM[battle.team[u]] if alive else DEAD)
        if not alive:
            continue
        if battle.team[u] == 0:
            draw_text(img, str(u), cy, cx, 1, (255, 255, 255))
        top, left, width = int(cy - r - 6), int(cx - r), int(2 * r)
        fill_rect(img, top, left, top + 3, left + width, BAR_BACK)
        fill_rect(img, top, left, top + 3, left + int(width * battle.hp[u] / battle.hp_max[u]), HEALTH)
        if battle.shield_max[u] > 0:
            fill_rect(img, top - 3, left, top, left + width, BAR_BACK)
            fill_rect(img, top - 3, left, top, left + int(width * battle.shield[u] / battle.shield_max[u]), SHIELD)
    return img

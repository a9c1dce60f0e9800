"""Tiny numpy drawing primitives for headless ``rgb_array`` rendering.

Frames are ``(H, W, 3)`` uint8 arrays drawn in place; no display, no pygame.
"""

from __future__ import annotations

import numpy as np

Color = tuple[int, int, int]

# 3x5 bitmap glyphs, one string of 15 bits per character (rows top to bottom).
_GLYPHS = {
    "0": "111101101101111",
    "1": "010110010010111",
    "2": "111001111100111",
    "3": "111001111001111",
    "4": "101101111001001",
    "5": "111100111001111",
    "6": "111100111101111",
    "7": "111001001001001",
    "8": "111101111101111",
    "9": "111101111001111",
    "+": "000010111010000",
    "-": "000000111000000",
    "/": "001001010100100",
    " ": "000000000000000",
}
_GLYPH_MASKS = {ch: np.array([int(b) for b in bits], bool).reshape(5, 3) for ch, bits in _GLYPHS.items()}


def fill_rect(img: np.ndarray, y0: int, x0: int, y1: int, x1: int, color: Color) -> None:
    """Fill rows ``y0:y1`` and columns ``x0:x1`` (clipped to the frame)."""
    h, w = img.shape[:2]
    img[max(y0, 0) : min(y1, h), max(x0, 0) : min(x1, w)] = color


def fill_circle(img: np.ndarray, cy: float, cx: float, radius: float, color: Color) -> None:
    h, w = img.shape[:2]
    y0, y1 = max(int(cy - radius), 0), min(int(cy + radius) + 2, h)
    x0, x1 = max(int(cx - radius), 0), min(int(cx + radius) + 2, w)
    if y0 >= y1 or x0 >= x1:
        return
    yy, xx = np.ogrid[y0:y1, x0:x1]
    inside = (yy + 0.5 - cy) ** 2 + (xx + 0.5 - cx) ** 2 <= radius**2
    img[y0:y1, x0:x1][inside] = color


def draw_text(img: np.ndarray, text: str, cy: float, cx: float, scale: int, color: Color) -> None:
    """Draw ``text`` (digits and ``+-/ ``) centred on ``(cy, cx)``."""
    width = (4 * len(text) - 1) * scale
    y = round(cy - 2.5 * scale)
    x = round(cx - width / 2)
    for ch in text:
        glyph = _GLYPH_MASKS.get(ch)
        if glyph is None:
            raise ValueError(f"no glyph for {ch!r}; draw_text supports {''.join(_GLYPHS)!r}")
        big = np.kron(glyph, np.ones((scale, scale), bool))
        h, w = img.shape[:2]
        gy0, gx0 = max(y, 0), max(x, 0)
        gy1, gx1 = min(y + big.shape[0], h), min(x + big.shape[1], w)
        if gy0 < gy1 and gx0 < gx1:
            img[gy0:gy1, gx0:gx1][big[gy0 - y : gy1 - y, gx0 - x : gx1 - x]] = color
        x += 4 * scale

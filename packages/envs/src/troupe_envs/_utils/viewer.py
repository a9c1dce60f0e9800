"""A pygame window that shows RGB frames (``render_mode="human"``)."""

from __future__ import annotations

import numpy as np


class Viewer:
    """Opens a window on first use; needs the ``render`` extra (pygame)."""

    def __init__(self, title: str) -> None:
        self.title = title
        self._screen = None
        self._clock = None
        self._pygame = None

    def show(self, frame: np.ndarray, fps: int) -> None:
        if self._pygame is None:
            try:
                import pygame
            except ImportError as err:  # pragma: no cover - depends on the installation
                raise ImportError(
                    'render_mode="human" needs pygame: pip install "troupe-envs[render]" '
                    '(or use render_mode="rgb_array", which needs nothing extra)'
                ) from err
            pygame.display.init()
            self._pygame = pygame
            self._clock = pygame.time.Clock()
        pygame = self._pygame
        height, width = frame.shape[:2]
        if self._screen is None or self._screen.get_size() != (width, height):
            self._screen = pygame.display.set_mode((width, height))
            pygame.display.set_caption(self.title)
        pygame.event.pump()
        surface = pygame.surfarray.make_surface(np.ascontiguousarray(frame.transpose(1, 0, 2)))
        self._screen.blit(surface, (0, 0))
        pygame.display.flip()
        if pygame.display.get_driver() not in ("dummy", "offscreen"):  # nobody watches a headless window
            self._clock.tick(fps)

    def close(self) -> None:
        if self._pygame is not None and self._screen is not None:
            self._pygame.display.quit()
        self._screen = None


def shown(viewer: Viewer | None, title: str, frame: np.ndarray, fps: int) -> Viewer:
    """``frame`` shown in ``viewer``, made (titled ``title``) on first use: the viewer to keep."""
    viewer = viewer if viewer is not None else Viewer(title)
    viewer.show(frame, fps)
    return viewer

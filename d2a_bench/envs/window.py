"""``render_mode="human"``: the camera's RGB frames in a pygame window, at the env's frame rate.

pygame is an optional extra (``d2a-bench[human]``); the window opens when the
env is constructed, so a missing pygame or display is reported there, not at
the first ``reset``. ``SDL_VIDEODRIVER=dummy`` gives a window that shows
nothing (what the tests use on machines without a display).
"""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np
from numpy.typing import NDArray

from d2a_bench.errors import InvalidArgumentError

SCALE = 4
"""Window pixels per pixel of a 128 px image (tiny on a screen otherwise); larger images get less."""


def human_available() -> bool:
    """Whether ``render_mode="human"`` can open a window here: pygame importable and, on Linux, a
    display (or an SDL video driver) named. What an env instance advertises follows it, so that
    Gymnasium's checker does not try the mode where it cannot work."""
    import importlib.util

    if importlib.util.find_spec("pygame") is None:
        return False
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or os.environ.get("SDL_VIDEODRIVER")
    )


class FrameWindow:
    """A window that shows one RGB frame per :meth:`show` call, at most ``fps`` times a second.

    Args:
        width: Image width [px].
        height: Image height [px].
        fps: Frames shown per second.
        title: The window's caption.

    Raises:
        InvalidArgumentError: if pygame is not installed or no display can be opened.
    """

    def __init__(self, width: int, height: int, fps: float, title: str) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # pygame greets on stdout otherwise
        try:
            import pygame
        except ImportError:
            raise InvalidArgumentError(
                "render_mode 'human' shows frames in a pygame window, and pygame is not installed: "
                "pip install 'd2a-bench[human]', or use render_mode rgb_array, depth_array or rgbd_tuple"
            ) from None
        self._pygame: Any = pygame
        if sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY")
            or os.environ.get("WAYLAND_DISPLAY")
            or os.environ.get("SDL_VIDEODRIVER")
        ):
            # Without a display SDL falls back to drivers that share (and, on closing,
            # terminate) the process's EGL display, which MuJoCo renders with.
            raise InvalidArgumentError(
                "render_mode 'human' needs a display (DISPLAY or WAYLAND_DISPLAY is not set); on a machine "
                "without one use render_mode rgb_array, depth_array or rgbd_tuple"
            )
        scale = max(1, SCALE * 128 // max(width, height))
        try:
            pygame.display.init()
            self._screen = pygame.display.set_mode((width * scale, height * scale))
        except pygame.error as exc:
            raise InvalidArgumentError(
                f"render_mode 'human' cannot open a window ({exc}); on a machine without a display use "
                "render_mode rgb_array, depth_array or rgbd_tuple"
            ) from None
        pygame.display.set_caption(title)
        self._clock = pygame.time.Clock()
        self._fps = fps

    def show(self, rgb: NDArray[np.uint8]) -> None:
        """Draws ``rgb`` (H, W, 3), scaled to the window, and waits for the frame's time slot."""
        pygame = self._pygame
        pygame.event.pump()  # keeps the window responsive
        surface = pygame.surfarray.make_surface(np.ascontiguousarray(rgb.transpose(1, 0, 2)))
        pygame.transform.scale(surface, self._screen.get_size(), self._screen)
        pygame.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        self._pygame.display.quit()

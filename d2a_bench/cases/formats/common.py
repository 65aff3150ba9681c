"""What the baselines' formats share: the 256x256 point canvas and the README beside the files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.trajectory_ops import resample

CANVAS = 256
"""Tora and MotionCtrl draw trajectories on a 256x256 canvas, whatever the video's size."""


def write_readme(folder: Path, text: str) -> None:
    """The baselines' own files cannot carry comments, so a README.txt states the conventions."""
    (folder / "README.txt").write_text(text.strip() + "\n")


def canvas_points(case: Case, frames: int) -> list[tuple[int, int]]:
    """The trajectory at ``frames`` instants, as integer points of the 256x256 canvas.

    Kept inside it (0..255): MotionCtrl indexes an array with the point, so 256, the
    canvas edge, would be out of bounds.
    """
    return resized_points(case, frames, (CANVAS, CANVAS))


def resized_points(case: Case, frames: int, size: tuple[int, int]) -> list[tuple[int, int]]:
    """The trajectory in pixels of the first frame resized to ``size`` (width, height), rounded.

    A resize scales corner-origin coordinates exactly (x' = x * W' / W); rounding keeps the
    points integers, which every baseline's ``int()`` then leaves as they are.
    """
    q = resample(case.trajectory, frames)
    w, h = size
    top_x, top_y = w - 1, h - 1
    return [
        (min(round(x * w / case.width), top_x), min(round(y * h / case.height), top_y)) for x, y in q[:, :2]
    ]


def write_canvas_txt(case: Case, folder: Path, frames: int) -> list[tuple[int, int]]:
    """``trajectory.txt``: one ``x,y`` line per point on the 256 canvas; returns the points."""
    points = canvas_points(case, frames)
    (folder / "trajectory.txt").write_text("".join(f"{x},{y}\n" for x, y in points))
    return points


def canvas_txt_doc(case: Case, frames: int) -> str:
    return (
        f'trajectory.txt: {frames} lines "x,y", integers on a {CANVAS}x{CANVAS} canvas (origin top-left, '
        f"x right, y down, 0..{CANVAS - 1}); a point maps to the {case.width}x{case.height} video as "
        f"x * {case.width} / {CANVAS}, y * {case.height} / {CANVAS}. One point per generated frame, "
        "evenly spaced in time over the episode."
    )


def first_frame_resized(case: Case, size: tuple[int, int]) -> np.ndarray:
    """The first frame resized to ``size`` (width, height) with PIL's bilinear filter."""
    from PIL import Image

    return np.asarray(Image.fromarray(case.first_rgb).resize(size, Image.Resampling.BILINEAR))


def mask_resized(case: Case, size: tuple[int, int]) -> np.ndarray:
    """The object mask resized to ``size`` (nearest neighbour, so it stays binary), 255 = object."""
    from PIL import Image

    mask = Image.fromarray(case.mask.astype(np.uint8) * 255)
    return np.asarray(mask.resize(size, Image.Resampling.NEAREST))

"""The reference image ``I_0^ref`` and the paper's ablation variants of it.

``I_0^ref`` (Draw2Act Sec. III-B) is the first frame with the object's start
point, its end point, and the trajectory polyline drawn on it, the line
colour-coded by relative depth d with a perceptual colormap (viridis: 0 =
nearest = dark purple, 1 = farthest = yellow). Lines are anti-aliased by
drawing at 4x resolution and averaging down. The colour bar legend is a
separate image (:func:`colour_bar`), never drawn into the reference itself.

Variants (the paper's Tables 2-3): ``first_frame`` (plain), ``first_depth``
(the first depth frame, colour-coded, which goes with ``first_frame`` for the
"first frame RGB + depth" condition), ``point_frame`` (start and end points),
``trajectory_2d`` (points and an uncoloured line) and ``trajectory_3d`` (the
full reference image).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from d2a_bench.camera import relative_depth
from d2a_bench.conditioning.colormap import depth_colour_u8
from d2a_bench.conditioning.trajectory_ops import check_trajectory
from d2a_bench.config import DepthConfig

VARIANTS = ("first_frame", "first_depth", "point_frame", "trajectory_2d", "trajectory_3d")
"""Reference variants, from the least to the most informative."""

START_RGB = (230, 40, 40)
"""Start point (the object, "red point" in the prompt)."""
END_RGB = (40, 200, 60)
"""End point (the destination, "green point" in the prompt)."""
LINE_2D_RGB = (255, 255, 255)
_SS = 4  # supersampling factor for anti-aliasing


def _sizes(width: int) -> tuple[float, float]:
    """Line width and point radius [px of the output] for an image width."""
    scale = width / 128
    return max(1.0, 2.0 * scale), max(1.5, 2.5 * scale)


def _draw(frame: NDArray[np.uint8], traj: NDArray[np.float64] | None, line: str | None) -> NDArray[np.uint8]:
    h, w = frame.shape[:2]
    if traj is None:
        return frame.copy()
    big = Image.fromarray(frame).resize((w * _SS, h * _SS), Image.Resampling.NEAREST)
    draw = ImageDraw.Draw(big)
    line_w, radius = _sizes(w)
    pts = [(float(x) * _SS, float(y) * _SS) for x, y in traj[:, :2]]
    if line is not None:
        width = max(1, round(line_w * _SS))
        for k in range(len(pts) - 1):
            if line == "depth":
                colour = tuple(int(c) for c in depth_colour_u8(0.5 * (traj[k, 2] + traj[k + 1, 2])))
            else:
                colour = LINE_2D_RGB
            draw.line([pts[k], pts[k + 1]], fill=colour, width=width)
            # Round joints so a bent polyline has no notches.
            r = width / 2
            draw.ellipse(
                (pts[k + 1][0] - r, pts[k + 1][1] - r, pts[k + 1][0] + r, pts[k + 1][1] + r), fill=colour
            )
    r = radius * _SS
    for (x, y), colour in ((pts[0], START_RGB), (pts[-1], END_RGB)):
        draw.ellipse(
            (x - r, y - r, x + r, y + r), fill=colour, outline=(255, 255, 255), width=max(1, _SS // 2)
        )
    return np.asarray(big.resize((w, h), Image.Resampling.BOX))


def reference_image(frame: NDArray[np.uint8], traj: NDArray[np.floating]) -> NDArray[np.uint8]:
    """``I_0^ref``: start and end points and the depth-coloured trajectory on the first frame.

    Args:
        frame: (H, W, 3) first RGB frame.
        traj: (N, 3) trajectory (x, y [px], d in [0, 1]).
    """
    h, w = frame.shape[:2]
    return _draw(frame, check_trajectory(traj, size=(w, h)), "depth")


def depth_image(depth_m: NDArray[np.floating], depth: DepthConfig) -> NDArray[np.uint8]:
    """A depth frame as RGB: relative depth through the same colormap."""
    return depth_colour_u8(relative_depth(depth_m, depth))


def reference_variants(
    frame: NDArray[np.uint8], depth_m: NDArray[np.floating], traj: NDArray[np.floating], depth: DepthConfig
) -> dict[str, NDArray[np.uint8]]:
    """Every variant in :data:`VARIANTS`, keyed by name, each (H, W, 3) uint8."""
    h, w = frame.shape[:2]
    q = check_trajectory(traj, size=(w, h))
    return {
        "first_frame": frame.copy(),
        "first_depth": depth_image(depth_m, depth),
        "point_frame": _draw(frame, q, None),
        "trajectory_2d": _draw(frame, q, "plain"),
        "trajectory_3d": _draw(frame, q, "depth"),
    }


def colour_bar(depth: DepthConfig, height: int = 256, width: int = 64) -> NDArray[np.uint8]:
    """The legend of the depth colours: near at the top, far at the bottom, labelled in metres."""
    bar_w = width // 3
    img = Image.new("RGB", (width, height), (255, 255, 255))
    d = np.linspace(0.0, 1.0, height - 20)
    strip = np.repeat(depth_colour_u8(d)[:, None, :], bar_w, axis=1)
    img.paste(Image.fromarray(strip), (2, 10))
    draw = ImageDraw.Draw(img)
    draw.text((bar_w + 5, 4), f"{depth.near_m:g} m", fill=(0, 0, 0))
    draw.text((bar_w + 5, height - 16), f"{depth.far_m:g} m", fill=(0, 0, 0))
    draw.text((bar_w + 5, height // 2 - 6), "d", fill=(0, 0, 0))
    return np.asarray(img)

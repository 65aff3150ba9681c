"""The depth-aware object trajectory ``q = {(x_i, y_i, d_i)}`` of an episode.

As the Draw2Act paper computes it: ``(x_i, y_i)`` is the centre of the
object's mask in frame i, and ``d_i`` the relative depth read from the depth
frame at that pixel, ``(z - near) / (far - near)`` clipped to [0, 1] (0 =
nearest). Pixel coordinates follow docs/design.md: origin at the top-left pixel
corner, so the centre of pixel (row r, column c) is (c + 0.5, r + 0.5).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from d2a_bench.camera import relative_depth
from d2a_bench.config import DepthConfig


class Trajectory(NamedTuple):
    """A per-frame object trajectory."""

    points: NDArray[np.float64]
    """(N, 3): x [px], y [px], relative depth d in [0, 1]."""
    visible: NDArray[np.bool_]
    """(N,): whether the object's mask was non-empty in that frame."""


def mask_centre(mask: NDArray[np.bool_]) -> tuple[float, float] | None:
    """Centre (x, y) [px] of a boolean (H, W) mask, or None when it is empty."""
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return None
    return float(cols.mean() + 0.5), float(rows.mean() + 0.5)


def depth_at(mask: NDArray[np.bool_], depth_m: NDArray[np.floating], x: float, y: float) -> float:
    """Planar depth [m] at pixel (x, y), taken from the mask where that pixel misses it.

    A concave or partly occluded mask can have its centre outside itself (the
    pixel then shows the gripper or the table); the median depth of the mask's
    own pixels is used instead.
    """
    h, w = mask.shape
    col, row = min(int(x), w - 1), min(int(y), h - 1)
    if mask[row, col]:
        return float(depth_m[row, col])
    return float(np.median(depth_m[mask]))


def trajectory_from_masks(
    masks: NDArray[np.bool_],
    depth_m: NDArray[np.floating],
    depth: DepthConfig,
    fallback_px: NDArray[np.float64],
    fallback_z_m: NDArray[np.float64],
) -> Trajectory:
    """The paper's trajectory from per-frame masks and depth.

    Args:
        masks: (N, H, W) object masks.
        depth_m: (N, H, W) planar depth [m].
        depth: The env's near/far planes for relative depth.
        fallback_px: (N, 2) pixel position used where a mask is empty (the
            projected object centre).
        fallback_z_m: (N,) planar depth [m] used where a mask is empty.
    """
    n = masks.shape[0]
    points = np.zeros((n, 3))
    visible = np.zeros(n, bool)
    for i in range(n):
        centre = mask_centre(masks[i])
        if centre is None:
            x, y = fallback_px[i]
            z = float(fallback_z_m[i])
        else:
            x, y = centre
            z = depth_at(masks[i], depth_m[i], x, y)
            visible[i] = True
        points[i] = (x, y, float(relative_depth(z, depth)))
    return Trajectory(points, visible)

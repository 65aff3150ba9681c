"""Checking, resampling and rescaling depth-aware trajectories ``q = (x, y, d)``.

Conventions (docs/design.md): x, y in pixels, origin at the top-left pixel corner,
x right, y down; d = relative depth in [0, 1], 0 = nearest. One point per frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from d2a_bench.errors import InvalidArgumentError


def check_trajectory(
    points: NDArray[np.floating], n_frames: int | None = None, size: tuple[int, int] | None = None
) -> NDArray[np.float64]:
    """Returns ``points`` as a float (N, 3) array after checking it.

    Args:
        points: (N, 3) trajectory.
        n_frames: Expected N, if known.
        size: (width, height) the pixel coordinates must lie in, if known.

    Raises:
        InvalidArgumentError: for a wrong shape or length, NaNs or infinities,
            d outside [0, 1], or points outside the image.
    """
    q = np.asarray(points, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 3:
        raise InvalidArgumentError(f"a trajectory is an (N, 3) array of (x, y, d), got shape {q.shape}")
    if q.shape[0] < 2:
        raise InvalidArgumentError(f"a trajectory needs at least 2 points, got {q.shape[0]}")
    if n_frames is not None and q.shape[0] != n_frames:
        raise InvalidArgumentError(
            f"the trajectory has {q.shape[0]} points but the video has {n_frames} frames; "
            "resample it with d2a_bench.conditioning.trajectory_ops.resample"
        )
    if not np.all(np.isfinite(q)):
        bad = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
        raise InvalidArgumentError(f"the trajectory has NaN or infinite values at points {bad[:5].tolist()}")
    if np.any(q[:, 2] < 0) or np.any(q[:, 2] > 1):
        raise InvalidArgumentError("relative depth d must lie in [0, 1] (0 = nearest)")
    if size is not None:
        w, h = size
        outside = (q[:, 0] < 0) | (q[:, 0] > w) | (q[:, 1] < 0) | (q[:, 1] > h)
        if outside.any():
            raise InvalidArgumentError(
                f"trajectory points {np.flatnonzero(outside)[:5].tolist()} lie outside the {w}x{h} image"
            )
    return q


def resample(points: NDArray[np.floating], n: int) -> NDArray[np.float64]:
    """The trajectory at ``n`` evenly spaced instants of the same time span.

    Point i of the result sits at time ``i / (n - 1)`` of the episode and is
    linearly interpolated (x, y and d alike); the first and last points are kept
    exactly, and a straight trajectory stays straight.
    """
    q = check_trajectory(points)
    if n < 2:
        raise InvalidArgumentError(f"resample to at least 2 points, got {n}")
    t_old = np.linspace(0.0, 1.0, q.shape[0])
    t_new = np.linspace(0.0, 1.0, n)
    return np.stack([np.interp(t_new, t_old, q[:, k]) for k in range(3)], axis=1)


def rescale(
    points: NDArray[np.floating], src_size: tuple[int, int], dst_size: tuple[int, int]
) -> NDArray[np.float64]:
    """Pixel coordinates of the same points in an image resized from ``src_size`` to ``dst_size``.

    With the corner origin a resize scales coordinates exactly: x' = x * W'/W.
    Sizes are (width, height); d is unchanged.
    """
    q = check_trajectory(points)
    out = q.copy()
    out[:, 0] *= dst_size[0] / src_size[0]
    out[:, 1] *= dst_size[1] / src_size[1]
    return out

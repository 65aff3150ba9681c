"""A pixel-only object tracker: the object's path in any video, from its first-frame mask.

The evaluator extracts every method's object trajectory with this tracker, so
each is measured the same way and none through the simulator. It models the
object's colour from the first-frame mask against the rest of the frame (a
ratio of chromaticity histograms, the objects being plain-coloured), then in
each frame takes the connected region of object-coloured pixels nearest the
previous position inside a search window and reports its centroid: the same
"mask centre" definition the ground-truth trajectory uses. A frame where no
such region is found (the object hidden, or a generator that lost it) is
marked not found, and its position interpolated between the frames around it
(held after the last one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.trajectory import mask_centre

_BINS = 24
_DARK = 90.0
"""Pixels with r + g + b below this are too dark to have a colour."""
_SIZE_PX = 6.0
"""How many pixels of distance a factor e in region size weighs, when choosing a region."""


@dataclass(frozen=True)
class TrackerConfig:
    search_radius_frac: float = 0.15
    """Half-size of the search window, as a fraction of the image width (19 px at 128)."""
    min_ratio: float = 2.0
    """A pixel is object-coloured when its colour is this many times likelier on the object."""
    min_pixels: int = 3
    """Fewer object-coloured pixels than this in the window count as not found."""


@dataclass(frozen=True, eq=False)
class Track:
    points: NDArray[np.float64]
    """(N, 2) x, y [px] per frame (docs/design.md's pixel convention)."""
    found: NDArray[np.bool_]
    """(N,) whether the object was seen in that frame."""


def chroma_bins(rgb: NDArray[np.uint8]) -> NDArray[np.int64]:
    """Per pixel, a bin of (r, g) chromaticity; brightness is left out, so the
    object keeps its bin in the fingers' shade. Pixels too dark for their
    chromaticity to mean anything get the extra bin ``_BINS**2``."""
    x = rgb.astype(np.float64) + 1.0
    s = x.sum(axis=-1)
    r = np.minimum((x[..., 0] / s * _BINS).astype(np.int64), _BINS - 1)
    g = np.minimum((x[..., 1] / s * _BINS).astype(np.int64), _BINS - 1)
    return np.where(s < _DARK, _BINS * _BINS, r * _BINS + g)


def interior(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The mask eroded by one pixel (its edge pixels blend with the background), if anything is left."""
    inner = mask.copy()
    inner[1:] &= mask[:-1]
    inner[:-1] &= mask[1:]
    inner[:, 1:] &= mask[:, :-1]
    inner[:, :-1] &= mask[:, 1:]
    return inner if inner.sum() >= 4 else mask


def saturation(rgb: NDArray[np.uint8]) -> NDArray[np.float64]:
    x = rgb.astype(np.float64)
    hi = x.max(axis=-1)
    return (hi - x.min(axis=-1)) / np.maximum(hi, 1.0)


def colour_ratio(first: NDArray[np.uint8], mask: NDArray[np.bool_]) -> NDArray[np.float64]:
    bins = chroma_bins(first)
    n = _BINS * _BINS + 1
    obj = np.bincount(bins[interior(mask)], minlength=n).astype(np.float64)
    rest = np.bincount(bins[~mask], minlength=n).astype(np.float64)
    # Spread each histogram a little so near-identical colours share evidence.
    obj, rest = _smooth_bins(obj), _smooth_bins(rest)
    ratio = (obj / max(obj.sum(), 1.0)) / (rest / max(rest.sum(), 1.0) + 1e-6)
    ratio[-1] = 0.0  # dark pixels are never the object
    return ratio


def _smooth_bins(h: NDArray[np.float64]) -> NDArray[np.float64]:
    grid = h[:-1].reshape(_BINS, _BINS)
    out = grid.copy()
    for axis in (0, 1):
        out = out + 0.5 * (np.roll(grid, 1, axis) + np.roll(grid, -1, axis))
    return np.append(out.reshape(-1), h[-1])


def _components(mask: NDArray[np.bool_]) -> list[NDArray[np.int64]]:
    """4-connected regions of a small boolean window, as arrays of flat indices."""
    h, w = mask.shape
    seen = np.zeros_like(mask)
    regions = []
    for start in np.flatnonzero(mask):
        if seen.flat[start]:
            continue
        stack, members = [int(start)], []
        seen.flat[start] = True
        while stack:
            i = stack.pop()
            members.append(i)
            y, x = divmod(i, w)
            for ny, nx in ((y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)):
                if 0 <= ny < h and 0 <= nx < w and mask[ny, nx] and not seen[ny, nx]:
                    seen[ny, nx] = True
                    stack.append(ny * w + nx)
        regions.append(np.array(members))
    return regions


def checked_video_and_mask(
    video: NDArray[np.uint8], first_mask: NDArray[np.bool_]
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """A tracker's inputs as arrays: (N, H, W, 3) uint8 video and a non-empty (H, W) boolean mask.

    Raises:
        InvalidArgumentError: for any other shape or type, or an empty mask.
    """
    video = np.asarray(video)
    if video.ndim != 4 or video.shape[-1] != 3 or video.dtype != np.uint8:
        raise InvalidArgumentError(
            f"the tracker takes (N, H, W, 3) uint8 video, got {video.shape} {video.dtype}"
        )
    first_mask = np.asarray(first_mask, bool)
    if first_mask.shape != video.shape[1:3] or not first_mask.any():
        raise InvalidArgumentError("the first-frame mask must match the video's size and not be empty")
    return video, first_mask


def track_object(
    video: NDArray[np.uint8], first_mask: NDArray[np.bool_], config: TrackerConfig | None = None
) -> Track:
    """The object's centre in every frame of ``video`` (N, H, W, 3), starting from ``first_mask``."""
    cfg = config or TrackerConfig()
    video, first_mask = checked_video_and_mask(video, first_mask)
    n, h, w = video.shape[:3]
    ratio = colour_ratio(video[0], first_mask)
    # Plain-coloured objects are saturated and the arm is not: a pixel must be
    # at least half as saturated as the object's typical pixel.
    min_sat = 0.5 * float(np.median(saturation(video[0])[interior(first_mask)]))
    radius = max(4, round(cfg.search_radius_frac * w))
    start = mask_centre(first_mask)
    assert start is not None
    points = np.zeros((n, 2))
    found = np.zeros(n, bool)
    points[0], found[0] = start, True
    x, y = start
    vx = vy = 0.0
    size = float(first_mask.sum())
    lost = 0
    for t in range(1, n):
        # Search around where the object would be at its recent velocity; the
        # window widens for every frame it stays unseen (carried behind the arm).
        px, py = x + vx, y + vy
        r = int(radius * min(1.5, 1 + 0.25 * lost))
        x0, x1 = max(0, int(px) - r), min(w, int(px) + r + 1)
        y0, y1 = max(0, int(py) - r), min(h, int(py) + r + 1)
        patch = video[t, y0:y1, x0:x1]
        window = (ratio[chroma_bins(patch)] >= cfg.min_ratio) & (saturation(patch) >= min_sat)
        best: tuple[float, float, int] | None = None
        best_d = np.inf
        for region in _components(window):
            if region.size < cfg.min_pixels:
                continue
            ry, rx = np.divmod(region, x1 - x0)
            cx, cy = x0 + rx.mean() + 0.5, y0 + ry.mean() + 0.5
            # Near the last position and of the object's size: a patch of floor or
            # a distractor of a similar colour is usually far, or much larger or smaller.
            d = np.hypot(cx - px, cy - py) + _SIZE_PX * abs(np.log(region.size / size))
            if d < best_d:
                best, best_d = (cx, cy, region.size), d
        if best is not None:
            vx, vy = 0.5 * (best[0] - x) / (lost + 1), 0.5 * (best[1] - y) / (lost + 1)
            x, y = best[0], best[1]
            size = 0.7 * size + 0.3 * best[2]
            found[t], lost = True, 0
        else:
            lost += 1
        points[t] = (x, y)
    # The video is complete, so a gap (the object behind the fingers while it is
    # carried) is filled by interpolating between the frames around it.
    seen = np.flatnonzero(found)
    for k in range(2):
        points[:, k] = np.interp(np.arange(n), seen, points[seen, k])
    return Track(points, found)

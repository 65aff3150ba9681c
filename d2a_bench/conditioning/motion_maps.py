"""Per-frame control maps drawn from a case's trajectory, as the seed baselines draw theirs.

The seed baselines of the paper's Table 1 each turn a drawn trajectory into images, one a
generated frame, that a control network reads (issue 29 re-implements their conditioning on the
tiny U-Net; ``generator.variants``):

- Tora and MotionCtrl: the displacement between consecutive trajectory points, written at the
  point and spread by a 2-D Gaussian into dense flow (:func:`displacement_maps`);
- DragAnything: a Gaussian heat map at the point, which also carries the entity's features
  (:func:`point_heat_maps`; the features are the denoiser's latents of the first frame pooled
  inside the mask, multiplied in by the pipeline, which has the latents);
- LeviTor: control points from K-means on the object mask, moved with the trajectory, each
  drawn with its relative depth (:func:`depth_point_maps`).

All maps are on a grid of ``grid`` x ``grid`` cells over the frame (the denoiser's latent grid),
frames 1 .. N-1 (the ones the U-Net generates), float32, shaped (channels, N - 1, grid, grid).
Coordinates follow docs/design.md: pixels of the case's frame, origin at the top-left corner.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from d2a_bench.conditioning.trajectory_ops import check_trajectory
from d2a_bench.errors import InvalidArgumentError


def _gaussians(points: NDArray[np.floating], grid: int, sigma: float) -> NDArray[np.float32]:
    """(P, 2) points in grid units -> (P, grid, grid) Gaussians of peak 1 at cell centres."""
    centres = np.arange(grid) + 0.5
    dx = centres[None, None, :] - points[:, 0, None, None]
    dy = centres[None, :, None] - points[:, 1, None, None]
    return np.exp(-(dx**2 + dy**2) / (2.0 * sigma**2)).astype(np.float32)


def _to_grid(trajectory: NDArray[np.floating], size: tuple[int, int], grid: int) -> NDArray[np.float64]:
    """(N, >=2) points in pixels of a (width, height) frame -> (N, 2) in grid cells."""
    w, h = size
    return np.asarray(trajectory[:, :2], np.float64) * np.array([grid / w, grid / h])


def displacement_maps(
    trajectory: NDArray[np.floating], size: tuple[int, int], grid: int, sigma: float = 1.0
) -> NDArray[np.float32]:
    """(2, N - 1, grid, grid): frame i's map holds the trajectory's step from frame i - 1 to i
    (dx, dy, in grid cells) at frame i - 1's point, spread by a Gaussian of ``sigma`` cells (the
    sparse displacement, Gaussian-filtered; peak = the displacement)."""
    q = _to_grid(check_trajectory(trajectory, size=size), size, grid)
    if len(q) < 2:
        raise InvalidArgumentError("a displacement map needs a trajectory of at least 2 points")
    steps = np.diff(q, axis=0)  # (N - 1, 2)
    spread = _gaussians(q[:-1], grid, sigma)  # (N - 1, g, g)
    return (steps.T[:, :, None, None] * spread[None]).astype(np.float32)


def point_heat_maps(
    trajectory: NDArray[np.floating], size: tuple[int, int], grid: int, sigma: float
) -> NDArray[np.float32]:
    """(1, N - 1, grid, grid): a Gaussian of peak 1 at frames 1 .. N-1's trajectory points."""
    q = _to_grid(check_trajectory(trajectory, size=size), size, grid)
    return _gaussians(q[1:], grid, sigma)[None]


def mask_sigma(mask: NDArray[np.bool_], grid: int) -> float:
    """A Gaussian's width for the object, in grid cells: half its equivalent-circle radius (at
    least half a cell), as DragAnything sizes its heat map by the entity."""
    radius_px = np.sqrt(mask.sum() / np.pi)
    return max(0.5, 0.5 * radius_px * grid / mask.shape[1])


def kmeans_points(mask: NDArray[np.bool_], k: int, iterations: int = 20) -> NDArray[np.float64]:
    """(min(k, pixels), 2) K-means centres of the mask's pixel centres (x, y) [px]; deterministic
    (farthest-point seeds, the first the pixel nearest the centroid)."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        raise InvalidArgumentError("the object mask is empty")
    pts = np.stack([xs, ys], 1).astype(np.float64) + 0.5
    k = min(k, len(pts))
    seeds = [int(np.argmin(((pts - pts.mean(0)) ** 2).sum(1)))]
    dist = ((pts - pts[seeds[0]]) ** 2).sum(1)
    for _ in range(k - 1):
        seeds.append(int(np.argmax(dist)))
        dist = np.minimum(dist, ((pts - pts[seeds[-1]]) ** 2).sum(1))
    c = pts[seeds]
    for _ in range(iterations):
        label = np.argmin(((pts[:, None] - c[None]) ** 2).sum(2), 1)
        new = np.array([pts[label == j].mean(0) if (label == j).any() else c[j] for j in range(k)])
        if np.allclose(new, c):
            break
        c = new
    return c


def depth_point_maps(
    trajectory: NDArray[np.floating],
    mask: NDArray[np.bool_],
    first_depth: NDArray[np.floating],
    grid: int,
    points: int = 4,
    sigma: float = 0.5,
) -> NDArray[np.float32]:
    """(2, N - 1, grid, grid): LeviTor's control points, drawn per frame.

    The K-means centres of the mask move with the trajectory (the object's step from frame 0 to
    frame i, the rigid motion a centre trajectory gives); each carries its relative depth, the
    first frame's at the point plus the trajectory's depth change. Channel 0 is the depth of
    the nearest point's Gaussian (its value where that Gaussian is largest), channel 1 the
    points' presence (the largest Gaussian), both 0 away from every point.

    Args:
        trajectory: (N, 3) the case's trajectory (x, y [px], d relative depth).
        mask: (H, W) the object in the first frame.
        first_depth: (H, W) the first frame's relative depth in [0, 1].
        grid: cells a side of the maps.
        points: K of the K-means.
        sigma: the Gaussians' width [cells].
    """
    h, w = mask.shape
    q = check_trajectory(trajectory, size=(w, h))
    centres = kmeans_points(mask, points)
    px = np.clip(centres.astype(int), 0, [w - 1, h - 1])
    depth0 = np.asarray(first_depth, np.float64)[px[:, 1], px[:, 0]]
    out = np.zeros((2, len(q) - 1, grid, grid), np.float32)
    for i in range(1, len(q)):
        moved = centres + (q[i, :2] - q[0, :2])
        g = _gaussians(_to_grid(moved, (w, h), grid), grid, sigma)  # (P, g, g)
        depth = np.clip(depth0 + (q[i, 2] - q[0, 2]), 0.0, 1.0)
        nearest = np.argmax(g, 0)
        out[1, i - 1] = g.max(0)
        out[0, i - 1] = depth[nearest] * out[1, i - 1]
    return out

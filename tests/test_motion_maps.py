"""The seed baselines' control maps (``conditioning.motion_maps``), on hand-made trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.conditioning.motion_maps import (
    depth_point_maps,
    displacement_maps,
    kmeans_points,
    mask_sigma,
    point_heat_maps,
)
from d2a_bench.errors import InvalidArgumentError


def _line(n: int = 5, step: float = 8.0) -> np.ndarray:
    """A trajectory moving ``step`` px right a frame from (18, 34) px, depth 0.5 falling 0.05 a frame."""
    t = np.arange(n, dtype=np.float64)
    return np.stack([18.0 + step * t, np.full(n, 34.0), 0.5 - 0.05 * t], 1)


def test_displacement_maps_hold_each_step_at_the_previous_point():
    """On a 128 px frame and a 32-cell grid (4 px a cell), an 8 px step is 2 cells, written at
    the previous point's cell and spread by a Gaussian; nothing in y, nothing far away."""
    maps = displacement_maps(_line(), (128, 128), 32, sigma=1.0)
    assert maps.shape == (2, 4, 32, 32) and maps.dtype == np.float32
    for i in range(4):
        x_cell = int((18.0 + 8.0 * i) / 4)  # frame i's point: the map of frame i + 1
        peak = np.unravel_index(np.argmax(maps[0, i]), (32, 32))
        assert peak == (34 // 4, x_cell)
        assert maps[0, i].max() == pytest.approx(2.0, rel=0.05)
    assert np.abs(maps[1]).max() < 1e-6
    assert np.abs(maps[0, :, :, 28:]).max() < 1e-3  # far from the path
    with pytest.raises(InvalidArgumentError):
        displacement_maps(_line(n=1), (128, 128), 32)


def test_heat_maps_peak_at_the_generated_frames_points_sized_by_the_object():
    heat = point_heat_maps(_line(), (128, 128), 32, sigma=1.5)
    assert heat.shape == (1, 4, 32, 32) and heat.max() <= 1.0
    assert [int(np.argmax(heat[0, i]) % 32) for i in range(4)] == [int((26 + 8 * i) / 4) for i in range(4)]
    mask = np.zeros((128, 128), bool)
    mask[40:56, 40:56] = True  # 256 px: radius 9.0 px, 2.26 cells; half of it
    assert mask_sigma(mask, 32) == pytest.approx(0.5 * np.sqrt(256 / np.pi) / 4)
    mask[:] = False
    mask[0, 0] = True
    assert mask_sigma(mask, 32) == 0.5  # at least half a cell


def test_kmeans_finds_separate_blobs_and_is_deterministic():
    mask = np.zeros((64, 64), bool)
    mask[10:14, 10:14] = True
    mask[40:44, 50:54] = True
    centres = kmeans_points(mask, 2)
    assert sorted(map(tuple, np.round(centres, 3))) == [(12.0, 12.0), (52.0, 42.0)]
    assert np.array_equal(kmeans_points(mask, 2), centres)
    assert kmeans_points(mask, 100).shape == (32, 2)  # no more centres than pixels
    with pytest.raises(InvalidArgumentError, match="empty"):
        kmeans_points(np.zeros((4, 4), bool), 2)


def test_depth_points_move_with_the_trajectory_carrying_their_depth():
    """The control points shift with the trajectory, and each carries the first frame's depth
    at it plus the trajectory's depth change."""
    mask = np.zeros((128, 128), bool)
    mask[30:38, 14:22] = True  # around the trajectory's first point (18, 34)
    first = np.full((128, 128), 0.7)
    maps = depth_point_maps(_line(), mask, first, 32, points=4, sigma=0.5)
    assert maps.shape == (2, 4, 32, 32)
    for i in range(4):
        present = maps[1, i]
        y, x = np.unravel_index(np.argmax(present), (32, 32))
        assert abs(x - (18 + 8 * (i + 1)) / 4) <= 1.5 and abs(y - 34 / 4) <= 1.5
        depth = maps[0, i][present > 0.5] / present[present > 0.5]
        assert np.allclose(depth, 0.7 - 0.05 * (i + 1))
    assert maps[:, :, :, 28:].max() < 1e-3

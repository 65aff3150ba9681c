"""Resampling, rescaling and checking trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.conditioning.trajectory_ops import check_trajectory, resample, rescale
from d2a_bench.errors import InvalidArgumentError

LINE = np.stack([np.linspace(10, 90, 49), np.linspace(20, 60, 49), np.linspace(0.2, 0.8, 49)], axis=1)


@pytest.mark.parametrize("n", [16, 25, 49, 97])
def test_straight_stays_straight(n):
    """A straight trajectory resampled to any frame count stays on its line, ends included."""
    q = resample(LINE, n)
    assert q.shape == (n, 3)
    np.testing.assert_allclose(q[0], LINE[0])
    np.testing.assert_allclose(q[-1], LINE[-1])
    direction = (LINE[-1] - LINE[0]) / np.linalg.norm(LINE[-1] - LINE[0])
    offsets = q - LINE[0]
    residual = offsets - np.outer(offsets @ direction, direction)
    assert np.abs(residual).max() < 1e-9
    assert np.all(np.diff(q[:, 0]) > 0)


def test_resampling_to_the_same_count_is_identity():
    """Resampling N points to N points changes nothing."""
    rng = np.random.default_rng(0)
    q = np.c_[rng.uniform(0, 128, (49, 2)), rng.uniform(0, 1, 49)]
    np.testing.assert_allclose(resample(q, 49), q)


def test_rescale_follows_the_corner_origin():
    """Doubling the resolution doubles coordinates; a pixel centre stays a pixel centre."""
    q = np.array([[0.5, 0.5, 0.1], [127.5, 63.5, 0.9]])
    out = rescale(q, (128, 128), (256, 256))
    np.testing.assert_allclose(out[:, :2], [[1.0, 1.0], [255.0, 127.0]])
    np.testing.assert_allclose(out[:, 2], q[:, 2])


@pytest.mark.parametrize(
    ("points", "kwargs", "message"),
    [
        (np.zeros((5, 2)), {}, "shape"),
        (np.array([[1.0, 2.0, np.nan], [3.0, 4.0, 0.5]]), {}, "NaN"),
        (np.zeros((5, 3)), {"n_frames": 49}, "49 frames"),
        (np.array([[1.0, 1.0, 1.5], [2.0, 2.0, 0.5]]), {}, r"\[0, 1\]"),
        (np.array([[1.0, 1.0, 0.5], [200.0, 2.0, 0.5]]), {"size": (128, 128)}, "outside"),
        (np.zeros((1, 3)), {}, "at least 2"),
    ],
)
def test_bad_trajectories_are_rejected(points, kwargs, message):
    """Wrong shapes, NaNs, wrong lengths, out-of-range depth and off-image points get clear errors."""
    with pytest.raises(InvalidArgumentError, match=message):
        check_trajectory(points, **kwargs)

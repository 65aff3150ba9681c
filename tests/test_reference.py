"""The reference image and its ablation variants."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.conditioning.colormap import depth_colour, depth_colour_u8
from d2a_bench.conditioning.reference import (
    END_RGB,
    START_RGB,
    VARIANTS,
    colour_bar,
    reference_image,
    reference_variants,
)
from d2a_bench.config import DepthConfig

BLACK = np.zeros((128, 128, 3), np.uint8)
DEPTH = DepthConfig(1.0, 2.0)


def _path(d: float) -> np.ndarray:
    """A horizontal path across the middle of the image, constant depth."""
    x = np.linspace(20, 108, 30)
    return np.stack([x, np.full_like(x, 64.0), np.full_like(x, d)], axis=1)


@pytest.mark.parametrize("d", [0.0, 0.3, 0.7, 1.0])
def test_line_colour_encodes_depth(d):
    """On the line, away from its ends, the pixel colour is the colormap's colour for d."""
    img = reference_image(BLACK, _path(d))
    np.testing.assert_allclose(img[64, 64].astype(int), depth_colour_u8(d).astype(int), atol=3)


def test_ends_are_marked_and_the_rest_is_untouched():
    """The start is red, the end green, and pixels far from the path keep the first frame."""
    frame = np.full((128, 128, 3), 90, np.uint8)
    img = reference_image(frame, _path(0.5))
    np.testing.assert_allclose(img[64, 20].astype(int), START_RGB, atol=40)
    np.testing.assert_allclose(img[64, 108].astype(int), END_RGB, atol=40)
    np.testing.assert_array_equal(img[:50], frame[:50])
    assert img.shape == frame.shape  # the colour bar is never drawn into the image


def test_line_is_anti_aliased():
    """A diagonal line has intermediate colours at its edges, not only line or background."""
    q = np.array([[10.0, 10.0, 1.0], [110.0, 70.0, 1.0]])
    img = reference_image(BLACK, q).astype(int)
    full = depth_colour_u8(1.0).astype(int)
    partial = (img.sum(axis=2) > 0) & (np.abs(img - full).sum(axis=2) > 30)
    assert partial.sum() > 20


def test_variants_differ_as_the_paper_describes():
    """point_frame has no line, trajectory_2d a white one, trajectory_3d a coloured one."""
    depth = np.full((128, 128), 1.5, np.float32)
    v = reference_variants(BLACK, depth, _path(0.2), DEPTH)
    assert set(v) == set(VARIANTS)
    np.testing.assert_array_equal(v["first_frame"], BLACK)
    assert v["point_frame"][64, 64].sum() == 0
    assert v["trajectory_2d"][64, 64].min() > 200
    np.testing.assert_allclose(v["trajectory_3d"][64, 64].astype(int), depth_colour_u8(0.2), atol=3)
    np.testing.assert_allclose(v["first_depth"][5, 5].astype(int), depth_colour_u8(0.5), atol=1)


def test_colormap_is_perceptually_ordered():
    """Luminance rises monotonically from near (0) to far (1)."""
    rgb = depth_colour(np.linspace(0, 1, 101))
    luminance = rgb @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(luminance) > 0)


def test_colour_bar_is_a_separate_legend():
    """The colour bar is its own image, near colour at the top."""
    bar = colour_bar(DEPTH)
    assert bar.shape == (256, 64, 3)
    np.testing.assert_allclose(bar[11, 5].astype(int), depth_colour_u8(0.0), atol=3)

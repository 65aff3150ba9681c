"""The evaluator's metrics on known inputs, and the pixel-only tracker on ground-truth video."""

from __future__ import annotations

import math

import numpy as np
import pytest

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.metrics.consistency import feature_consistency
from d2a_bench.metrics.scores import (
    motion_smoothness_linear,
    psnr,
    ssim,
    temporal_flickering,
    trajectory_l1_px,
    wilson_interval,
)
from d2a_bench.metrics.tracker import track_object


def test_wilson_interval_matches_known_values():
    """Known Wilson intervals: 8/10 -> (0.490, 0.943); 0/10 -> (0, 0.278); no trials -> (0, 1)."""
    low, high = wilson_interval(8, 10)
    assert (low, high) == pytest.approx((0.4902, 0.9433), abs=1e-3)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(InvalidArgumentError):
        wilson_interval(3, 2)


@pytest.mark.parametrize("n", [1, 4, 10, 100, 1000])
def test_wilson_interval_contains_the_rate_with_exact_ends(n):
    """Every interval holds its rate; all successes reach exactly 1, none exactly 0."""
    for k in range(n + 1):
        low, high = wilson_interval(k, n)
        assert 0.0 <= low <= k / n <= high <= 1.0
    assert wilson_interval(n, n)[1] == 1.0 and wilson_interval(0, n)[0] == 0.0


def test_trajectory_l1_is_mean_of_abs_dx_plus_abs_dy():
    ref = np.array([[0.0, 0.0, 0.5], [10.0, 10.0, 0.5]])
    obs = np.array([[1.0, 2.0], [10.0, 7.0]])
    assert trajectory_l1_px(ref, obs) == pytest.approx((3 + 3) / 2)
    assert trajectory_l1_px(ref, obs, valid=[True, False]) == pytest.approx(3.0)
    assert math.isnan(trajectory_l1_px(ref, obs, valid=[False, False]))
    with pytest.raises(InvalidArgumentError):
        trajectory_l1_px(ref, obs[:1])


def test_flickering_follows_vbench_formula():
    """Frames alternating between 0 and 51 differ by 51 everywhere: (255 - 51) / 255 = 0.8."""
    video = np.zeros((4, 8, 8, 3), np.uint8)
    video[1::2] = 51
    assert temporal_flickering(video) == pytest.approx(0.8)
    assert temporal_flickering(np.zeros((3, 4, 4, 3), np.uint8)) == 1.0
    # Restricted to a mask: only the left half flickers; the right half is the "background".
    half = np.zeros((4, 8, 8, 3), np.uint8)
    half[1::2, :, :4] = 255
    background = np.zeros((4, 8, 8), bool)
    background[:, :, 4:] = True
    assert temporal_flickering(half, background) == 1.0
    assert temporal_flickering(half) == pytest.approx(0.5)


def test_motion_smoothness_is_exact_for_linear_motion_and_not_for_jumps():
    ramp = np.stack([np.full((4, 4, 3), 10 * i, np.uint8) for i in range(7)])
    assert motion_smoothness_linear(ramp) == pytest.approx(1.0)
    jumpy = ramp.copy()
    jumpy[3] = 0  # rebuilt as (20 + 40) / 2 = 30: off by 30 on one of the 3 dropped frames
    assert motion_smoothness_linear(jumpy) == pytest.approx((255 - 10) / 255)


def test_psnr_and_ssim_on_known_pairs():
    rng = np.random.default_rng(0)
    a = rng.random((2, 32, 32))
    assert psnr(a, a, 1.0) == math.inf
    assert psnr(np.zeros(4), np.full(4, 0.1), 1.0) == pytest.approx(20.0)
    assert ssim(a, a, 1.0) == pytest.approx(1.0)
    noisy = np.clip(a + rng.normal(0, 0.2, a.shape), 0, 1)
    assert ssim(a, noisy, 1.0) < 0.9


def test_feature_consistency():
    same = np.ones((5, 3))
    assert feature_consistency(same) == pytest.approx(1.0)
    flip = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
    # frame 1: (prev -1, first -1) -> -1; frame 2: (prev -1, first 1) -> 0; mean -0.5
    assert feature_consistency(flip) == pytest.approx(-0.5)


def test_tracker_follows_the_object_on_ground_truth_video(make):
    """Initialised only from the first-frame mask, the tracker stays within 1.5 px of the true path."""
    import d2a_bench  # noqa: F401
    from d2a_bench.rollout import record_episode

    env = make()
    errors = []
    for seed in (11, 12, 13, 14):
        ep = record_episode(env, seed)
        track = track_object(ep.rgb, ep.mask[0])
        errors.append(trajectory_l1_px(ep.trajectory, track.points))
    assert np.mean(errors) <= 1.5, errors


def test_tracker_checks_its_inputs():
    with pytest.raises(InvalidArgumentError):
        track_object(np.zeros((3, 8, 8), np.uint8), np.ones((8, 8), bool))
    with pytest.raises(InvalidArgumentError):
        track_object(np.zeros((3, 8, 8, 3), np.uint8), np.zeros((8, 8), bool))

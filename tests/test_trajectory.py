"""The paper's trajectory: mask centres with relative depth."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.config import DepthConfig
from d2a_bench.trajectory import depth_at, mask_centre, trajectory_from_masks


def test_single_pixel_centre_follows_the_corner_origin():
    """Pixel (row 2, column 5) has its centre at (5.5, 2.5)."""
    mask = np.zeros((8, 8), bool)
    mask[2, 5] = True
    assert mask_centre(mask) == (5.5, 2.5)
    assert mask_centre(np.zeros((4, 4), bool)) is None


def test_depth_falls_back_to_the_mask_when_the_centre_misses_it():
    """A ring-shaped mask's centre pixel is not in the mask; its median depth is used."""
    mask = np.zeros((5, 5), bool)
    mask[0, :] = mask[-1, :] = mask[:, 0] = mask[:, -1] = True
    depth = np.full((5, 5), 9.0)
    depth[mask] = 2.0
    assert depth_at(mask, depth, 2.5, 2.5) == 2.0


def test_empty_masks_use_the_fallback():
    """Frames where the object is hidden take the projected centre and say so."""
    masks = np.zeros((2, 4, 4), bool)
    masks[0, 1, 1] = True
    depth = np.full((2, 4, 4), 2.0)
    traj = trajectory_from_masks(
        masks, depth, DepthConfig(1.0, 3.0), np.array([[0, 0], [3.0, 1.0]]), np.array([2.0, 2.5])
    )
    np.testing.assert_allclose(traj.points, [[1.5, 1.5, 0.5], [3.0, 1.0, 0.75]])
    assert traj.visible.tolist() == [True, False]


def test_recorded_trajectory_follows_the_object(small_dataset):
    """In an expert episode the trajectory starts at the object and ends near the target."""
    from d2a_bench.dataset.reader import iter_episodes

    for ep in iter_episodes(small_dataset):
        K, T = ep.intrinsics, ep.T_world_cam
        from d2a_bench.camera import Intrinsics, project

        intr = Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2], *ep.resolution)
        target_px, _ = project(np.array([[*ep.target_m, ep.object_pose[-1, 2]]]), intr, T)
        assert np.linalg.norm(ep.trajectory[-1, :2] - target_px[0]) < 4.0
        assert np.all((ep.trajectory[:, 2] >= 0) & (ep.trajectory[:, 2] <= 1))
        assert ep.trajectory_visible[0]


@pytest.mark.slow
def test_mask_centres_agree_with_projected_centres(make):
    """Over 50 seeds at 128x128, mask centres lie within 1.5 px of the projected 3-D centre on average."""
    from d2a_bench.camera import project
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.rollout import record_episode

    env = make()
    expert = PickPlaceExpert(env)
    base = env.unwrapped
    errors = []
    for seed in range(50):
        ep = record_episode(env, 5000 + seed, expert)
        centre_px, _ = project(ep.object_pose[:, :3], base.intrinsics, base.T_world_cam)
        errors.append(np.linalg.norm(ep.trajectory[:, :2] - centre_px, axis=1))
    err = np.concatenate(errors)
    assert err.mean() <= 1.5
    assert np.median(err) <= 1.0
    # The worst frames are those where the fingers hide part of the object.
    assert err.max() < 5.0

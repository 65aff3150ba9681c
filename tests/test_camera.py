"""Pinhole camera maths and the pixel convention."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench import get_env_config
from d2a_bench.camera import T_world_cam, intrinsics, project, relative_depth
from d2a_bench.config import DepthConfig


def test_lookat_point_projects_to_the_image_centre():
    """The look-at point lands on the principal point (W/2, H/2) at its distance."""
    cam = get_env_config("D2A-PickPlace-v0").camera
    K, T = intrinsics(cam), T_world_cam(cam)
    xy, z = project(np.array([cam.lookat_m]), K, T)
    np.testing.assert_allclose(xy[0], (cam.width / 2, cam.height / 2), atol=1e-9)
    assert z[0] == pytest.approx(np.linalg.norm(np.subtract(cam.lookat_m, cam.pos_m)))


def test_image_axes_point_right_and_down():
    """A point above the look-at point appears higher (smaller y) in the image."""
    cam = get_env_config("D2A-PickPlace-v0").camera
    K, T = intrinsics(cam), T_world_cam(cam)
    xy, _ = project(np.array([cam.lookat_m, np.add(cam.lookat_m, (0, 0, 0.1))]), K, T)
    assert xy[1, 1] < xy[0, 1]


def test_projection_matches_the_rendered_object(make):
    """The projected object centre lies on the object's pixels in the rendered frame."""
    env = make()
    for seed in range(5):
        _obs, info = env.reset(seed=seed)
        x, y = info["object_px"]
        ids = env.unwrapped.object_geom_ids()
        geoms = set(env.unwrapped.ids.slot_geoms[0])
        assert int(ids[int(y), int(x)]) in geoms


def test_relative_depth_clips_to_unit_range():
    """Relative depth is 0 at near, 1 at far, clipped outside."""
    d = DepthConfig(near_m=1.0, far_m=3.0)
    np.testing.assert_allclose(relative_depth(np.array([0.5, 1.0, 2.0, 3.0, 100.0]), d), [0, 0, 0.5, 1, 1])

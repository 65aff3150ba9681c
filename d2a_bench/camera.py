"""Pinhole camera maths, in the conventions of docs/design.md.

Pixel coordinates: origin at the top-left pixel corner, x right, y down, in
pixels; the centre of pixel (row i, column j) is (j + 0.5, i + 0.5). Camera
frame ``cam``: OpenCV style, x right, y down, z along the optical axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from d2a_bench.config import CameraConfig, DepthConfig

_WORLD_UP = np.array([0.0, 0.0, 1.0])

NO_RETURN_DEPTH_M = 65.535
"""Planar depth [m] of pixels that see no geometry, in observations, files and cases alike.

It is the largest value 16-bit millimetres hold (65535), so it passes through
the lossless depth files unchanged; every depth input is clipped to the
workspace (``near_m``..``far_m``) before use, where it reads as "far".
"""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px]."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @property
    def matrix(self) -> NDArray[np.float64]:
        """The 3x3 matrix K."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


def intrinsics(cam: CameraConfig) -> Intrinsics:
    """Intrinsics of a MuJoCo camera with vertical field of view ``fovy_deg``."""
    f = (cam.height / 2) / math.tan(math.radians(cam.fovy_deg) / 2)
    return Intrinsics(f, f, cam.width / 2, cam.height / 2, cam.width, cam.height)


def look_at_rotation(pos_m: NDArray[np.float64], lookat_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """R_world_cam (OpenCV camera axes as columns) for a camera looking at a point."""
    forward = np.asarray(lookat_m, float) - np.asarray(pos_m, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, _WORLD_UP)
    if np.linalg.norm(right) < 1e-9:  # looking straight down or up
        right = np.array([0.0, -1.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.stack([right, down, forward], axis=1)


def T_world_cam(cam: CameraConfig) -> NDArray[np.float64]:
    """4x4 pose of the (OpenCV) camera frame in the world frame."""
    T = np.eye(4)
    T[:3, :3] = look_at_rotation(np.asarray(cam.pos_m), np.asarray(cam.lookat_m))
    T[:3, 3] = cam.pos_m
    return T


def mujoco_xyaxes(cam: CameraConfig) -> tuple[float, ...]:
    """MuJoCo's camera ``xyaxes`` (x right, y up; it looks along -z)."""
    R = look_at_rotation(np.asarray(cam.pos_m), np.asarray(cam.lookat_m))
    return (*R[:, 0], *(-R[:, 1]))


def project(
    points_world_m: NDArray[np.float64], K: Intrinsics, T_world_cam_: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Projects world points to pixels.

    Args:
        points_world_m: (n, 3) points in the world frame [m].
        K: Camera intrinsics.
        T_world_cam_: 4x4 camera pose in the world.

    Returns:
        ``(xy_px, z_m)``: (n, 2) pixel coordinates and (n,) planar depth [m].
    """
    pts = np.atleast_2d(np.asarray(points_world_m, float))
    R, t = T_world_cam_[:3, :3], T_world_cam_[:3, 3]
    p_cam = (pts - t) @ R  # (n, 3) = R^T (p - t)
    z = p_cam[:, 2]
    x = K.fx * p_cam[:, 0] / z + K.cx
    y = K.fy * p_cam[:, 1] / z + K.cy
    return np.stack([x, y], axis=1), z


def relative_depth(z_m: NDArray[np.floating] | float, depth: DepthConfig) -> NDArray[np.float64]:
    """``(z - near) / (far - near)`` clipped to [0, 1]; 0 is nearest."""
    z = np.asarray(z_m, dtype=np.float64)
    return np.clip((z - depth.near_m) / (depth.far_m - depth.near_m), 0.0, 1.0)

"""Training data for the policy: episodes in memory, clips, and generator-like augmentations.

Augmentations (``augment_clip``), chosen to mimic what video generators get
wrong: Gaussian blur, pixel noise, per-clip and per-frame colour shifts (gain
and offset per channel), small spatial jitter (a whole-clip shift plus per-frame
wobble), duplicated frames (a stalled video; the labels stall with it), and
depth noise, blur and offset.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from numpy.typing import NDArray

from d2a_bench.camera import relative_depth
from d2a_bench.config import DepthConfig
from d2a_bench.dataset.reader import episode_folders, read_episode
from d2a_bench.errors import DatasetError


@dataclass(frozen=True, eq=False)
class EpisodeArrays:
    """A dataset held in memory, ready for batching."""

    rgb: NDArray[np.uint8]  # (E, N, H, W, 3), decoded from the H.264 videos
    depth: NDArray[np.float16]  # (E, N, H, W) relative depth in [0, 1]
    joints: NDArray[np.float32]  # (E, N, 7)
    gripper: NDArray[np.float32]  # (E, N)
    seeds: tuple[int, ...]
    hand: NDArray[np.float32] | None = None
    """(E, N, 2) the projected end-effector site (x, y) as fractions of the frame side."""


def resized(
    rgb: NDArray[np.uint8], rel: NDArray[np.floating], size: int
) -> tuple[NDArray[np.uint8], NDArray]:
    """(N, H, W, 3) frames and (N, H, W) relative depth at ``size`` x ``size``, filtered as the
    policy's inference resizes a video (bilinear, antialiased for RGB)."""
    import torch
    import torch.nn.functional as F

    x = torch.from_numpy(np.array(rgb, dtype=np.float32)).permute(0, 3, 1, 2)
    x = F.interpolate(x, size=(size, size), mode="bilinear", antialias=True, align_corners=False)
    d = torch.from_numpy(np.array(rel, dtype=np.float32))[:, None]
    d = F.interpolate(d, size=(size, size), mode="bilinear", align_corners=False)
    out = x.permute(0, 2, 3, 1).round().clamp(0, 255).numpy().astype(np.uint8)
    return out, d[:, 0].numpy()


def load_episodes(
    root: Path | Sequence[Path], depth: DepthConfig, limit: int | None = None, size: int | None = None
) -> EpisodeArrays:
    """Decodes a dataset's successful episodes into arrays, resized to ``size`` when given (a
    320x320 dataset trains the 128x128 policy as its videos will be read).

    Several datasets (of one frame count and size, e.g. two envs') are read in the order given,
    ``limit`` episodes at most from each.

    The arrays are allocated once, from the first episode's shapes, and filled episode by
    episode: stacking per-episode arrays held twice the data at the peak, and the freed
    episodes stayed in the process (12.6 GB resident for 1500 episodes instead of ~6.5).
    """
    roots = [root] if isinstance(root, (str, Path)) else list(root)
    folders = []
    for one in roots:
        mine = episode_folders(Path(one))[:limit]
        if not mine:
            raise DatasetError(f"{one} holds no successful episodes to train on")
        folders += mine
    arrays: dict[str, NDArray] = {}
    seeds = []
    for k, folder in enumerate(folders):
        ep = read_episode(folder)
        frames, rel = ep.rgb, relative_depth(ep.depth_m, depth)
        if size is not None and frames.shape[1:3] != (size, size):
            frames, rel = resized(frames, rel, size)
        row = {
            "rgb": frames,
            "depth": rel.astype(np.float16),
            "joints": ep.joints.astype(np.float32),
            "gripper": ep.gripper.astype(np.float32),
            "hand": (ep.ee_px / np.array([ep.rgb.shape[2], ep.rgb.shape[1]])).astype(np.float32),
        }
        if not arrays:
            arrays = {key: np.empty((len(folders), *v.shape), v.dtype) for key, v in row.items()}
        for key, value in row.items():
            if value.shape != arrays[key].shape[1:]:
                raise DatasetError(
                    f"{folder}: {key} is {value.shape}, the first episode's {arrays[key].shape[1:]}"
                )
            arrays[key][k] = value
        seeds.append(ep.seed)
    return EpisodeArrays(
        arrays["rgb"], arrays["depth"], arrays["joints"], arrays["gripper"], tuple(seeds), arrays["hand"]
    )


def sample_clips(
    data: EpisodeArrays, batch: int, frames: int, rng: np.random.Generator, hands: bool = False
) -> tuple[torch.Tensor, ...]:
    """A batch of clips.

    Returns:
        rgb (B, T, 3, H, W) in [0, 1], depth (B, T, 1, H, W), joints (B, T, 7), gripper (B, T),
        and each clip's first frame index in its episode (B,); with ``hands``, then the hand's
        position (B, T, 2) (``EpisodeArrays.hand``). The draws are the same either way.
    """
    e = rng.integers(0, data.rgb.shape[0], batch)
    n = data.rgb.shape[1]
    start = rng.integers(0, n - frames + 1, batch)
    idx = start[:, None] + np.arange(frames)[None]
    rgb = torch.from_numpy(data.rgb[e[:, None], idx]).permute(0, 1, 4, 2, 3).float() / 255.0
    depth = torch.from_numpy(data.depth[e[:, None], idx].astype(np.float32))[:, :, None]
    joints = torch.from_numpy(data.joints[e[:, None], idx])
    gripper = torch.from_numpy(data.gripper[e[:, None], idx])
    if not hands:
        return rgb, depth, joints, gripper, torch.from_numpy(start)
    if data.hand is None:
        raise DatasetError("these episodes were loaded without the hand's position")
    return rgb, depth, joints, gripper, torch.from_numpy(start), torch.from_numpy(data.hand[e[:, None], idx])


def _blur(x: torch.Tensor, sigma: float) -> torch.Tensor:
    if sigma < 0.3:
        return x
    radius = max(1, round(2 * sigma))
    t = torch.arange(-radius, radius + 1, dtype=x.dtype)
    k = torch.exp(-0.5 * (t / sigma) ** 2)
    k = k / k.sum()
    c = x.shape[1]
    x = F.conv2d(
        F.pad(x, (radius, radius, 0, 0), mode="replicate"), k.view(1, 1, 1, -1).repeat(c, 1, 1, 1), groups=c
    )
    return F.conv2d(
        F.pad(x, (0, 0, radius, radius), mode="replicate"), k.view(1, 1, -1, 1).repeat(c, 1, 1, 1), groups=c
    )


def _shift(x: torch.Tensor, dx: int, dy: int) -> torch.Tensor:
    if dx == 0 and dy == 0:
        return x
    p = max(abs(dx), abs(dy))
    padded = F.pad(x, (p, p, p, p), mode="replicate")
    h, w = x.shape[-2:]
    return padded[..., p - dy : p - dy + h, p - dx : p - dx + w]


def augment_clip(
    rgb: torch.Tensor,
    depth: torch.Tensor,
    joints: torch.Tensor,
    gripper: torch.Tensor,
    rng: np.random.Generator,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Applies the module's augmentations to a batch of clips, each clip its own draw."""
    rgb, depth, joints, gripper = rgb.clone(), depth.clone(), joints.clone(), gripper.clone()
    b, t = rgb.shape[:2]
    for i in range(b):
        if rng.random() < 0.3:  # a stalled video: some frames repeat the previous one
            for j in np.flatnonzero(rng.random(t - 1) < 0.15) + 1:
                rgb[i, j], depth[i, j], joints[i, j], gripper[i, j] = (
                    rgb[i, j - 1],
                    depth[i, j - 1],
                    joints[i, j - 1],
                    gripper[i, j - 1],
                )
        sigma = float(rng.uniform(0.0, 1.2)) if rng.random() < 0.6 else 0.0
        dx, dy = (int(v) for v in rng.integers(-3, 4, 2))
        gain = 1.0 + rng.uniform(-0.08, 0.08, 3)
        offset = rng.uniform(-0.05, 0.05, 3)
        frames = []
        for k in range(t):
            x = rgb[i, k : k + 1]
            jx, jy = (int(v) for v in rng.integers(-1, 2, 2)) if rng.random() < 0.3 else (0, 0)
            x = _shift(_blur(x, sigma), dx + jx, dy + jy)
            g = torch.tensor(gain * (1.0 + rng.uniform(-0.02, 0.02, 3)), dtype=x.dtype).view(1, 3, 1, 1)
            o = torch.tensor(offset, dtype=x.dtype).view(1, 3, 1, 1)
            x = x * g + o + torch.randn_like(x) * float(rng.uniform(0.0, 0.03))
            frames.append(x)
            d = _shift(_blur(depth[i, k : k + 1], sigma), dx + jx, dy + jy)
            depth[i, k] = (d + float(rng.uniform(-0.02, 0.02)) + torch.randn_like(d) * 0.01)[0]
        rgb[i] = torch.cat(frames).clamp(0, 1)
    return rgb, depth.clamp(0, 1), joints, gripper

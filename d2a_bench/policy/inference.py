"""Loading a policy checkpoint and predicting joints from a video.

Input checks (each a clear :class:`~d2a_bench.errors.InvalidArgumentError`):
RGB must be (N, H, W, 3) uint8 and depth (N, H, W) metres; the ``rgbd``
policy needs depth. A video of another resolution is resized to the policy's
(with a warning), since generators often run at their own size; the frame
count is the caller's business (the evaluator checks it against the case).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from numpy.typing import NDArray

from d2a_bench.camera import relative_depth
from d2a_bench.checkpoint_io import load_checkpoint
from d2a_bench.config import DepthConfig
from d2a_bench.errors import CheckpointError, InvalidArgumentError
from d2a_bench.policy.configuration_policy import PolicyConfig
from d2a_bench.policy.modeling_policy import MultimodalPolicy
from d2a_bench.policy.training import CHECKPOINT_SCHEMA


@dataclass(frozen=True, eq=False)
class JointPrediction:
    """Per-frame predictions for one video."""

    joints: NDArray[np.float64]
    """(N, 7) joint angles [rad]."""
    gripper: NDArray[np.float64]
    """(N,) probability that the gripper is commanded closed."""


SHIPPED_DIR = Path(__file__).resolve().parent / "checkpoints"
"""Where the shipped ``rgbd.pt`` and ``rgb.pt`` live, each with a model card beside it."""


def resolve_policy(name_or_path: str | Path) -> Path:
    """``rgbd`` / ``rgb`` name the shipped checkpoints; anything else is a path."""
    if str(name_or_path) in ("rgbd", "rgb"):
        return SHIPPED_DIR / f"{name_or_path}.pt"
    return Path(name_or_path)


def load_policy(name_or_path: str | Path) -> MultimodalPolicy:
    """A trained policy: a shipped one by name (``rgbd``, ``rgb``) or a checkpoint file."""
    path = resolve_policy(name_or_path)
    if not path.is_file():
        raise CheckpointError(f"no policy checkpoint at {path}")
    ckpt = load_checkpoint(path)
    if ckpt.get("schema") != CHECKPOINT_SCHEMA:
        raise CheckpointError(f"{path} is not a d2a-bench policy checkpoint ({CHECKPOINT_SCHEMA})")
    state = ckpt.get("state") or {}
    if state.get("stage", "policy") != "policy" or int(state.get("step", 1)) < 1:
        # Scoring with it would report its untrained guesses as a method's failures.
        raise CheckpointError(
            f"{path} holds an untrained policy (stage {state.get('stage')!r}, {state.get('step')} policy "
            "steps): finish its training with train-policy --out on the same file"
        )
    try:
        model = MultimodalPolicy(PolicyConfig.from_dict(ckpt["policy_config"]))
        model.load_state_dict(ckpt["model"])
    except (KeyError, TypeError, RuntimeError) as exc:
        raise CheckpointError(f"{path} does not match this version's policy network ({exc})") from exc
    model.eval()
    return model


def _check_video(
    rgb: Any, depth_m: Any, uses_depth: bool
) -> tuple[NDArray[np.uint8], NDArray[np.float32] | None]:
    rgb = np.asarray(rgb)
    if rgb.ndim != 4 or rgb.shape[-1] != 3:
        raise InvalidArgumentError(f"an RGB video is (N, H, W, 3); got shape {rgb.shape}")
    if rgb.dtype != np.uint8:
        raise InvalidArgumentError(f"an RGB video is uint8; got {rgb.dtype}")
    if depth_m is None:
        if uses_depth:
            raise InvalidArgumentError(
                "the rgbd policy needs a depth video; score RGB-only videos with the rgb policy"
            )
        return rgb, None
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.shape != rgb.shape[:3]:
        raise InvalidArgumentError(f"the depth video is {depth.shape} but the RGB video is {rgb.shape[:3]}")
    if not np.all(np.isfinite(depth)):
        raise InvalidArgumentError("the depth video has NaN or infinite values")
    return rgb, depth


def predict(model: MultimodalPolicy, rgb: Any, depth_m: Any = None) -> JointPrediction:
    """Joint angles and gripper state for every frame of a video.

    Args:
        model: A loaded policy.
        rgb: (N, H, W, 3) uint8 frames.
        depth_m: (N, H, W) planar depth [m]; required by ``rgbd`` policies, ignored by ``rgb``.
    """
    cfg = model.config
    rgb, depth = _check_video(rgb, depth_m if cfg.uses_depth else None, cfg.uses_depth)
    n = rgb.shape[0]
    if n > cfg.max_frames:
        raise InvalidArgumentError(f"the policy takes at most {cfg.max_frames} frames, got {n}")
    size = cfg.autoencoder.image_size
    x = torch.from_numpy(rgb).permute(0, 3, 1, 2).float()[None] / 255.0
    d = None
    if depth is not None:
        rel = relative_depth(depth, DepthConfig(cfg.depth_near_m, cfg.depth_far_m)).astype(np.float32)
        d = torch.from_numpy(rel)[None, :, None]
    if rgb.shape[1:3] != (size, size):
        warnings.warn(
            f"resizing the {rgb.shape[2]}x{rgb.shape[1]} video to the policy's {size}x{size}", stacklevel=2
        )
        x = F.interpolate(x[0], size=(size, size), mode="bilinear", antialias=True, align_corners=False)[None]
        if d is not None:
            d = F.interpolate(d[0], size=(size, size), mode="bilinear", align_corners=False)[None]
    with torch.no_grad():
        out = model.forward_windows(x, d)
    return JointPrediction(
        joints=model.joints(out)[0].double().numpy(),
        gripper=torch.sigmoid(model.gripper_logit(out)[0]).double().numpy(),
    )

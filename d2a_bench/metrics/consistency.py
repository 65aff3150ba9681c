"""VBench-style subject and background consistency, through image-feature backends.

VBench scores subject consistency with DINO features and background
consistency with CLIP features: per frame, the mean of its feature's cosine
similarity to the previous frame's and to the first frame's, averaged over
frames. :func:`feature_consistency` is that formula. The backends need
pretrained weights, which this package never downloads: they are real when the
weights are on the machine (``D2A_DINOV2_WEIGHTS``, ``D2A_CLIP_WEIGHTS``) and
otherwise absent, and the evaluator then reports the columns as skipped
rather than inventing a number. The subject backend is DINOv2 (mean patch
token), not VBench's DINO ViT-B/16, hence the ``_dinov2`` in its column name.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from d2a_bench.errors import D2AError, InvalidArgumentError

FrameEncoder = Callable[[NDArray[np.uint8]], NDArray[np.float32]]
"""(H, W, 3) uint8 frame -> (D,) feature."""


def feature_consistency(features: ArrayLike) -> float:
    """VBench's consistency of per-frame features (N, D), N >= 2: in [-1, 1], 1 = unchanging."""
    f = np.asarray(features, dtype=np.float64)
    if f.ndim != 2 or f.shape[0] < 2:
        raise InvalidArgumentError(f"need (N, D) features of N >= 2 frames, got shape {f.shape}")
    f = f / np.maximum(np.linalg.norm(f, axis=1, keepdims=True), 1e-12)
    to_prev = np.sum(f[1:] * f[:-1], axis=1)
    to_first = f[1:] @ f[0]
    return float(np.mean(0.5 * (to_prev + to_first)))


def video_consistency(video: NDArray[np.uint8], encode: FrameEncoder) -> float:
    return feature_consistency(np.stack([encode(frame) for frame in video]))


def _dinov2() -> FrameEncoder | None:
    if not os.environ.get("D2A_DINOV2_WEIGHTS"):
        return None
    from d2a_bench.conditioning.object_features import Dinov2Encoder

    encoder = Dinov2Encoder()
    return lambda frame: encoder.encode(frame).reshape(encoder.dim, -1).mean(axis=1)


def _clip() -> FrameEncoder | None:
    folder = os.environ.get("D2A_CLIP_WEIGHTS")
    if not folder:
        return None
    if not Path(folder, "config.json").is_file():
        raise D2AError(f"D2A_CLIP_WEIGHTS={folder} is not a transformers CLIP model folder (no config.json)")
    try:
        import torch
        from transformers import CLIPImageProcessor, CLIPVisionModelWithProjection
    except ImportError as exc:
        raise D2AError("the CLIP backend needs the transformers package") from exc
    model = CLIPVisionModelWithProjection.from_pretrained(folder, local_files_only=True).eval()
    processor = CLIPImageProcessor.from_pretrained(folder, local_files_only=True)

    def encode(frame: NDArray[np.uint8]) -> NDArray[np.float32]:
        with torch.no_grad():
            inputs = processor(images=frame, return_tensors="pt")
            return model(**inputs).image_embeds[0].numpy().astype(np.float32)

    return encode


def consistency_backends() -> dict[str, FrameEncoder | None]:
    """``subject_consistency_dinov2`` and ``background_consistency_clip`` encoders, None where absent."""
    return {"subject_consistency_dinov2": _dinov2(), "background_consistency_clip": _clip()}

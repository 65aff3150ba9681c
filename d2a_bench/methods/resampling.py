"""``evaluate --method external --resample``: other models' videos brought to the case's frames and size.

Baselines return their own shapes (MotionCtrl and LeviTor 16 frames, DragAnything
20, Tora 49, at 576x320, 288x512, 256x256, ...). Resampling, in this order:

- **time**: to the case's N frames, linearly in time, the convention of
  :func:`~d2a_bench.conditioning.trajectory_ops.resample` for trajectories: output
  frame i shows the source at time ``i * (M - 1) / (N - 1)`` (in source frames), a
  blend of the two source frames around it weighted by distance (first and last
  frames kept exactly). The first frame stays the model's own: it is not replaced by
  the case's first frame, so a model that alters the scene is scored on what it made.
- **space**: to the case's width and height with PIL's bilinear filter (antialiased
  when shrinking); depth alike, per frame in float32.
- **aspect ratio**: a video whose width/height ratio differs from the case's by more
  than 1 % is refused unless ``aspect`` says how to map it, as the inverse of what
  was done to the model's input: ``stretch`` (the input was resized to another
  aspect, as LeviTor and DragAnything do: resize back, ignoring the ratio), ``crop``
  (the input was padded or letterboxed: keep the centre at the case's ratio) or
  ``letterbox`` (the input was centre-cropped: fit the video inside the case's frame,
  centred, black bars around).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from d2a_bench.errors import InvalidArgumentError

ASPECTS = ("stretch", "crop", "letterbox")
ASPECT_TOLERANCE = 0.01
"""Relative difference of width/height ratios below which two frames count as the same shape."""


class ResampleError(ValueError):
    """A video this resampling cannot map onto the case without a choice the user has not made."""


@dataclass(frozen=True)
class Resampling:
    """How external videos are brought to the case's N frames and size."""

    aspect: str | None = None
    """None: refuse other aspect ratios; else one of :data:`ASPECTS`."""

    def __post_init__(self) -> None:
        if self.aspect is not None and self.aspect not in ASPECTS:
            raise InvalidArgumentError(
                f"--resample-aspect is one of {', '.join(ASPECTS)}, got {self.aspect!r}"
            )

    def describe(self) -> dict[str, Any]:
        """What results.json records about the resampling."""
        return {
            "time": "linear in time: output frame i = source time i*(M-1)/(N-1), two nearest frames blended",
            "first_frame": "kept as generated (not replaced by the case's first frame)",
            "spatial": "PIL bilinear (antialiased when shrinking); depth alike in float32",
            "aspect": self.aspect or "refuse (the aspect ratio must match within 1 %)",
        }

    def apply(
        self, rgb: NDArray[np.uint8], depth: NDArray[np.floating] | None, n: int, size: tuple[int, int]
    ) -> tuple[NDArray[np.uint8], NDArray[np.float32] | None]:
        """(M, h, w, 3) RGB and optional (M, h, w) depth to (n, H, W, ...); size is (W, H)."""
        h, w = rgb.shape[1:3]
        box = self._source_box(w, h, size)
        out_rgb = self._spatial(resample_time(rgb.astype(np.float32), n), box, size)
        rgb8 = np.clip(np.rint(out_rgb), 0, 255).astype(np.uint8)
        if depth is None:
            return rgb8, None
        if depth.shape[:3] != rgb.shape[:3]:
            raise ResampleError(f"the depth video is {depth.shape}, the RGB video {rgb.shape[:3]}")
        return rgb8, self._spatial(resample_time(depth.astype(np.float32), n), box, size)

    def _source_box(
        self, w: int, h: int, size: tuple[int, int]
    ) -> tuple[int, int, int, int, int, int, int, int]:
        """(source x0, y0, x1, y1) to take and (target x0, y0, x1, y1) to fill."""
        tw, th = size
        ratio, target = w / h, tw / th
        whole = (0, 0, w, h, 0, 0, tw, th)
        if abs(ratio / target - 1.0) <= ASPECT_TOLERANCE or self.aspect == "stretch":
            return whole
        if self.aspect is None:
            raise ResampleError(
                f"the video is {w}x{h} (width/height {ratio:.2f}), the case {tw}x{th} ({target:.2f}): "
                "--resample keeps the aspect ratio unless --resample-aspect stretch|crop|letterbox "
                "says how (stretch when the model's input was resized to its size, as LeviTor and "
                "DragAnything do)"
            )
        if self.aspect == "crop":
            if ratio > target:  # too wide: keep the centre columns
                cw = round(h * target)
                x0 = (w - cw) // 2
                return (x0, 0, x0 + cw, h, 0, 0, tw, th)
            ch = round(w / target)
            y0 = (h - ch) // 2
            return (0, y0, w, y0 + ch, 0, 0, tw, th)
        # letterbox: the whole video, scaled to fit, centred
        if ratio > target:
            fh = round(tw / ratio)
            y0 = (th - fh) // 2
            return (0, 0, w, h, 0, y0, tw, y0 + fh)
        fw = round(th * ratio)
        x0 = (tw - fw) // 2
        return (0, 0, w, h, x0, 0, x0 + fw, th)

    @staticmethod
    def _spatial(
        frames: NDArray[np.float32], box: tuple[int, int, int, int, int, int, int, int], size: tuple[int, int]
    ) -> NDArray[np.float32]:
        sx0, sy0, sx1, sy1, tx0, ty0, tx1, ty1 = box
        tw, th = size
        out = np.zeros((frames.shape[0], th, tw, *frames.shape[3:]), np.float32)
        for i, frame in enumerate(frames[:, sy0:sy1, sx0:sx1]):
            out[i, ty0:ty1, tx0:tx1] = resize_float(frame, (tx1 - tx0, ty1 - ty0))
        return out


def resample_time(frames: NDArray[np.float32], n: int) -> NDArray[np.float32]:
    """``n`` frames at evenly spaced instants of the same span, linearly blended (ends kept)."""
    m = frames.shape[0]
    if m == n:
        return frames
    if m < 2:
        raise ResampleError(f"a video of {m} frame cannot be resampled in time")
    t = np.linspace(0.0, m - 1.0, n)
    i0 = np.minimum(np.floor(t).astype(int), m - 2)
    w = (t - i0).reshape(-1, *([1] * (frames.ndim - 1))).astype(np.float32)
    return (1.0 - w) * frames[i0] + w * frames[i0 + 1]


def resize_float(frame: NDArray[np.float32], size: tuple[int, int]) -> NDArray[np.float32]:
    """One (h, w) or (h, w, c) float frame to ``size`` (W, H), bilinear, channel by channel."""
    if frame.shape[1::-1] == size:
        return frame
    if frame.ndim == 2:
        return np.asarray(
            Image.fromarray(np.ascontiguousarray(frame, np.float32)).resize(size, Image.Resampling.BILINEAR)
        )
    return np.stack(
        [resize_float(np.ascontiguousarray(frame[..., c]), size) for c in range(frame.shape[2])], -1
    )

"""Object features propagated along the trajectory (``y_dino`` in Draw2Act).

As the paper builds it: the object's bounding box (from the first-frame mask)
is cropped from the first frame and encoded to a feature map; the map is
resized to the box's size at the latent resolution and pasted, on a blank
canvas, at the object's trajectory position in every frame; finally the
frames are interpolated in time down to the latent frame count. The result
has shape (C, n, h, w).

Encoders (``get_encoder(name)``):

- ``patch-projection`` (the offline default): every 14x14 RGB patch of the crop
  resized to 224x224 (DINOv2's patch grid, 16x16 patches) is projected to C
  channels by a fixed random matrix drawn from seed 0 (Gaussian, scaled by
  1/sqrt(588)). No learned weights and no download: it keeps the object's
  colour and texture, not DINOv2's semantics.
- ``dinov2``: DINOv2's last-layer patch tokens, loaded from local weights only
  (see :class:`Dinov2Encoder`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from d2a_bench.conditioning.trajectory_ops import check_trajectory
from d2a_bench.errors import D2AError, InvalidArgumentError

PATCH = 14
GRID = 16
_MEAN = np.array([0.485, 0.456, 0.406])
_STD = np.array([0.229, 0.224, 0.225])


class ObjectEncoder(Protocol):
    """Turns an RGB crop into a (C, GRID, GRID) feature map."""

    name: str
    dim: int

    def encode(self, crop: NDArray[np.uint8]) -> NDArray[np.float32]: ...


def _normalised(crop: NDArray[np.uint8]) -> NDArray[np.float64]:
    """The crop at 224x224, ImageNet-normalised, (224, 224, 3)."""
    size = PATCH * GRID
    img = Image.fromarray(crop).resize((size, size), Image.Resampling.BICUBIC)
    return (np.asarray(img, np.float64) / 255.0 - _MEAN) / _STD


class PatchProjectionEncoder:
    """Offline default: a fixed random linear projection of 14x14 RGB patches."""

    name = "patch-projection"

    def __init__(self, dim: int = 1024, seed: int = 0) -> None:
        if dim < 1:
            raise InvalidArgumentError(f"feature dim must be positive, got {dim}")
        self.dim = dim
        rng = np.random.default_rng(seed)
        fan_in = PATCH * PATCH * 3
        self._weight = rng.normal(0.0, 1.0 / np.sqrt(fan_in), (fan_in, dim))

    def encode(self, crop: NDArray[np.uint8]) -> NDArray[np.float32]:
        x = _normalised(crop)  # (224, 224, 3)
        patches = x.reshape(GRID, PATCH, GRID, PATCH, 3).transpose(0, 2, 1, 3, 4).reshape(GRID * GRID, -1)
        feats = patches @ self._weight  # (256, dim)
        return feats.T.reshape(self.dim, GRID, GRID).astype(np.float32)


class Dinov2Encoder:
    """DINOv2 ViT-L/14 patch features, from weights already on this machine.

    ``weights`` (or the ``D2A_DINOV2_WEIGHTS`` environment variable) names
    either a transformers model folder (``config.json`` + weights, e.g. a
    download of ``facebook/dinov2-large``) or a torch-hub checkout of
    ``facebookresearch/dinov2`` (with ``hubconf.py``) beside a
    ``dinov2_vitl14_pretrain.pth`` file. Nothing is downloaded.
    """

    name = "dinov2"
    dim = 1024

    def __init__(self, weights: str | Path | None = None) -> None:
        path = weights or os.environ.get("D2A_DINOV2_WEIGHTS")
        if not path or not Path(path).exists():
            raise D2AError(
                "the dinov2 encoder needs local DINOv2 weights: download facebook/dinov2-large "
                "(transformers) or clone facebookresearch/dinov2 with dinov2_vitl14_pretrain.pth, "
                "then pass its folder as weights= or set D2A_DINOV2_WEIGHTS; or use the offline "
                f"'patch-projection' encoder (got {path!r})"
            )
        try:
            import torch
        except ImportError as exc:
            raise D2AError("the dinov2 encoder needs torch: pip install torch==2.13.0") from exc
        self._torch = torch
        folder = Path(path)
        if (folder / "config.json").is_file():
            from transformers import AutoModel

            model = AutoModel.from_pretrained(folder, local_files_only=True)
            self._forward = lambda x: model(pixel_values=x).last_hidden_state[:, 1:]
        elif (folder / "hubconf.py").is_file():
            model = torch.hub.load(str(folder), "dinov2_vitl14", source="local", pretrained=False)
            state = torch.load(folder / "dinov2_vitl14_pretrain.pth", map_location="cpu", weights_only=True)
            model.load_state_dict(state)
            self._forward = lambda x: model.forward_features(x)["x_norm_patchtokens"]
        else:
            raise D2AError(f"{folder} holds neither config.json (transformers) nor hubconf.py (torch hub)")
        model.eval()

    def encode(self, crop: NDArray[np.uint8]) -> NDArray[np.float32]:
        torch = self._torch
        x = torch.from_numpy(_normalised(crop).transpose(2, 0, 1)[None].astype(np.float32))
        with torch.no_grad():
            tokens = self._forward(x)[0]  # (256, 1024)
        return tokens.T.reshape(self.dim, GRID, GRID).numpy().astype(np.float32)


ENCODERS = {"patch-projection": PatchProjectionEncoder, "dinov2": Dinov2Encoder}


def get_encoder(name: str = "patch-projection", **kwargs: object) -> ObjectEncoder:
    """An encoder by name (see the module docstring)."""
    if name not in ENCODERS:
        raise InvalidArgumentError(f"unknown object encoder {name!r}; known: {', '.join(ENCODERS)}")
    return ENCODERS[name](**kwargs)  # type: ignore[arg-type,no-any-return]


def mask_bbox(mask: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of the mask's bounding box, end-exclusive [px].

    Raises:
        InvalidArgumentError: for an empty mask.
    """
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        raise InvalidArgumentError("the object mask is empty: the object is not visible in the first frame")
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def _resize(feats: NDArray[np.float32], w: int, h: int) -> NDArray[np.float32]:
    """Bilinear resize of a (C, gh, gw) map to (C, h, w)."""
    _, gh, gw = feats.shape
    ys = np.clip((np.arange(h) + 0.5) * gh / h - 0.5, 0, gh - 1)
    xs = np.clip((np.arange(w) + 0.5) * gw / w - 0.5, 0, gw - 1)
    y0, x0 = np.floor(ys).astype(int), np.floor(xs).astype(int)
    y1, x1 = np.minimum(y0 + 1, gh - 1), np.minimum(x0 + 1, gw - 1)
    wy, wx = (ys - y0)[None, :, None], (xs - x0)[None, None, :]
    top = feats[:, y0][:, :, x0] * (1 - wx) + feats[:, y0][:, :, x1] * wx
    bottom = feats[:, y1][:, :, x0] * (1 - wx) + feats[:, y1][:, :, x1] * wx
    return (top * (1 - wy) + bottom * wy).astype(np.float32)


def _paste(
    canvas: NDArray[np.float32], patch: NDArray[np.float32], cx: float, cy: float, weight: float
) -> None:
    _, h, w = canvas.shape
    _, ph, pw = patch.shape
    x0, y0 = round(cx - pw / 2), round(cy - ph / 2)
    xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + pw, w), min(y0 + ph, h)
    if xa < xb and ya < yb:
        canvas[:, ya:yb, xa:xb] += weight * patch[:, ya - y0 : yb - y0, xa - x0 : xb - x0]


@dataclass(frozen=True, eq=False)
class ObjectTrack:
    """``y_dino`` kept sparse: the object's feature patch and where it is pasted at each time step.

    The dense map is (C, n, h, w) and zero away from the object; a trainer that holds thousands of
    cases keeps this instead (a patch of a few cells and 2n positions, about 10^4 times smaller)
    and renders only the time steps a batch needs. :meth:`dense` gives exactly the floats
    :func:`propagate_features` returns.
    """

    patch: NDArray[np.float32]
    """(C, ph, pw) the encoder's features of the object's first-frame box, on the latent grid."""
    places: NDArray[np.float64]
    """(n, 2, 3) per time step, its two neighbouring trajectory points as (cx, cy, weight) in
    latent cells (linear interpolation in time; a weight of 0 pastes nothing)."""
    latent_size: tuple[int, int]
    """(w, h) of the latent grid."""

    @property
    def steps(self) -> int:
        """n, the time steps."""
        return len(self.places)

    def dense(self, steps: Sequence[int] | NDArray[np.integer] | None = None) -> NDArray[np.float32]:
        """(C, len(steps), h, w) the map at ``steps`` (all n when None)."""
        chosen = range(self.steps) if steps is None else [int(t) for t in steps]
        lw, lh = self.latent_size
        out = np.zeros((self.patch.shape[0], len(chosen), lh, lw), np.float32)
        for k, t in enumerate(chosen):
            for cx, cy, weight in self.places[t]:
                if weight > 0:  # Python floats: a float32 product, as the dense map always had
                    _paste(out[:, k], self.patch, float(cx), float(cy), float(weight))
        return out


def object_track(
    first_rgb: NDArray[np.uint8],
    mask: NDArray[np.bool_],
    traj: NDArray[np.floating],
    encoder: ObjectEncoder,
    latent_size: tuple[int, int],
    latent_frames: int,
) -> ObjectTrack:
    """``y_dino`` as an :class:`ObjectTrack` (arguments as :func:`propagate_features`)."""
    h_img, w_img = first_rgb.shape[:2]
    if mask.shape != (h_img, w_img):
        raise InvalidArgumentError(f"mask shape {mask.shape} differs from the frame's {(h_img, w_img)}")
    q = check_trajectory(traj, size=(w_img, h_img))
    if latent_frames < 1 or min(latent_size) < 1:
        raise InvalidArgumentError("latent size and frame count must be positive")
    x0, y0, x1, y1 = mask_bbox(mask)
    feats = encoder.encode(np.ascontiguousarray(first_rgb[y0:y1, x0:x1]))
    lw, lh = latent_size
    sx, sy = lw / w_img, lh / h_img
    patch = _resize(feats, max(1, round((x1 - x0) * sx)), max(1, round((y1 - y0) * sy)))
    places = np.zeros((latent_frames, 2, 3))
    for t, time in enumerate(np.linspace(0.0, len(q) - 1, latent_frames)):
        a = int(np.floor(time))
        b = min(a + 1, len(q) - 1)
        alpha = float(time - a)
        for j, (frame, weight) in enumerate(((a, 1.0 - alpha), (b, alpha))):
            places[t, j] = (q[frame, 0] * sx, q[frame, 1] * sy, weight)
    return ObjectTrack(patch, places, (lw, lh))


def propagate_features(
    first_rgb: NDArray[np.uint8],
    mask: NDArray[np.bool_],
    traj: NDArray[np.floating],
    encoder: ObjectEncoder,
    latent_size: tuple[int, int],
    latent_frames: int,
) -> NDArray[np.float32]:
    """``y_dino``: the object's features placed along its trajectory.

    Args:
        first_rgb: (H, W, 3) first frame.
        mask: (H, W) object mask in the first frame.
        traj: (N, 3) trajectory in pixels of the first frame.
        encoder: Feature encoder.
        latent_size: (w, h) of the latent grid.
        latent_frames: n, the latent frame count (time is linearly interpolated).

    Returns:
        (C, n, h, w) float32, zero away from the object.
    """
    return object_track(first_rgb, mask, traj, encoder, latent_size, latent_frames).dense()

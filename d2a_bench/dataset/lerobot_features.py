"""What a LeRobot export holds: the format's constants, the features of ``meta/info.json``, and
how each frame's depth, mask, state and action become the values LeRobot loads."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from d2a_bench.camera import relative_depth
from d2a_bench.config import DepthConfig
from d2a_bench.episode import Episode
from d2a_bench.errors import MissingExtraError

CODEBASE_VERSION = "v3.0"
CHUNK_SIZE = 1000
"""Files per chunk folder (LeRobot's default)."""
DATA_FILE_MB = 100
VIDEO_FILE_MB = 200
"""A new data / video file starts once the current one would pass this size (LeRobot's defaults)."""
RGB_KEY = "observation.images.rgb"
DEPTH_KEY = "observation.images.depth"
MASK_KEY = "object.mask_rle"
JOINT_NAMES = tuple(f"joint{i}" for i in range(1, 8))


def require_pyarrow() -> Any:
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError as exc:
        raise MissingExtraError(
            "export-dataset --format lerobot needs pyarrow: pip install 'd2a-bench[lerobot]'"
        ) from exc
    return pyarrow


@dataclass(frozen=True)
class DepthEncoding(DepthConfig):
    """How depth becomes ``observation.images.depth``: the relative depth of the env's
    ``near_m`` / ``far_m`` (:func:`d2a_bench.camera.relative_depth`, clipped) in 256 levels."""

    @property
    def step_m(self) -> float:
        """Depth between two levels [m]."""
        return (self.far_m - self.near_m) / 255.0

    def encode(self, depth_m: NDArray[np.floating]) -> NDArray[np.uint8]:
        """(N, H, W) planar depth [m] -> (N, H, W) levels; no return (65.535 m) reads as far (255)."""
        return np.rint(relative_depth(depth_m, self) * 255.0).astype(np.uint8)

    def describe(self) -> dict[str, Any]:
        """What ``meta/info.json`` says of it."""
        return {
            "unit": "relative depth in [0, 1] as loaded (8-bit PNG, the same value in 3 channels)",
            "decode": "depth_m = near_m + value * (far_m - near_m)",
            "near_m": self.near_m,
            "far_m": self.far_m,
            "step_m": round(self.step_m, 6),
            "no_return": "clipped to far_m (value 1.0), as d2a-bench's own depth inputs read it",
        }


def features(height: int, width: int, fps: int, depth: DepthEncoding) -> dict[str, dict[str, Any]]:
    """The LeRobot features of an export (``meta/info.json``)."""
    scalar = {"shape": [1], "names": None}
    hwc = ["height", "width", "channels"]
    return {
        RGB_KEY: {
            "dtype": "video",
            "shape": [height, width, 3],
            "names": hwc,
            "info": {
                "video.height": height,
                "video.width": width,
                "video.codec": "h264",
                "video.pix_fmt": "yuv420p",
                "video.is_depth_map": False,
                "video.fps": fps,
                "video.channels": 3,
                "has_audio": False,
            },
        },
        DEPTH_KEY: {"dtype": "image", "shape": [height, width, 3], "names": hwc, "info": depth.describe()},
        MASK_KEY: {
            "dtype": "string",
            "shape": [1],
            "names": None,
            "info": {
                "encoding": "the object's pixels as COCO's uncompressed RLE in JSON: {\"size\": [H, W], "
                '"counts": [...]}, runs in column-major order, the first of background',
                "decode": "d2a_bench.dataset.lerobot_features.decode_mask_rle, or pycocotools' "
                "mask.decode(mask.frPyObjects(rle, H, W))",
                "why_not_an_image": "LeRobot's policies take every image feature as a camera input",
            },
        },
        "observation.state": {
            "dtype": "float64",
            "shape": [8],
            "names": [*(f"{j}.pos_rad" for j in JOINT_NAMES), "gripper.opening_m"],
        },
        "action": {
            "dtype": "float32",
            "shape": [8],
            "names": [*(f"{j}.target_rad" for j in JOINT_NAMES), "gripper.command"],
        },
        "success": {"dtype": "bool", **scalar},
        "next.done": {"dtype": "bool", **scalar},
        "object.pixel_xy": {"dtype": "float64", "shape": [2], "names": ["x_px", "y_px"]},
        "object.relative_depth": {"dtype": "float64", **scalar},
        "object.visible": {"dtype": "bool", **scalar},
        "timestamp": {"dtype": "float32", **scalar},
        "frame_index": {"dtype": "int64", **scalar},
        "episode_index": {"dtype": "int64", **scalar},
        "index": {"dtype": "int64", **scalar},
        "task_index": {"dtype": "int64", **scalar},
    }


def state_and_action(ep: Episode) -> tuple[NDArray[np.float64], NDArray[np.float32]]:
    """Every frame's ``observation.state`` (7 joints, finger opening) and ``action`` (the last
    frame repeats the last of the N-1 recorded actions)."""
    state = np.concatenate([ep.joints, ep.gripper_opening_m[:, None]], axis=1)
    return state, np.concatenate([ep.actions, ep.actions[-1:]], axis=0).astype(np.float32)


def png(frame: NDArray[np.uint8]) -> bytes:
    """One (H, W) or (H, W, 3) uint8 frame as PNG bytes."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(frame, dtype=np.uint8)).save(buffer, format="PNG", compress_level=6)
    return buffer.getvalue()


def depth_frames(depth_m: NDArray[np.floating], depth: DepthEncoding) -> NDArray[np.uint8]:
    """(N, H, W, 3): the encoded depth in each of three channels, as the PNGs hold it."""
    return np.repeat(depth.encode(depth_m)[..., None], 3, axis=-1)


def encode_mask_rle(mask: NDArray[np.bool_]) -> str:
    """One (H, W) mask as COCO's uncompressed RLE in JSON (column-major runs, background first)."""
    flat = np.asarray(mask, dtype=bool).flatten(order="F")
    edges = np.flatnonzero(np.diff(flat.astype(np.int8))) + 1
    bounds = np.concatenate([[0], edges, [flat.size]])
    counts = np.diff(bounds).tolist()
    if flat.size and flat[0]:
        counts = [0, *counts]  # COCO's runs start with background
    return json.dumps({"size": list(mask.shape), "counts": counts}, separators=(",", ":"))


def decode_mask_rle(text: str) -> NDArray[np.bool_]:
    """The (H, W) mask of :func:`encode_mask_rle`'s string."""
    rle = json.loads(text)
    height, width = rle["size"]
    values = np.arange(len(rle["counts"])) % 2 == 1
    flat = np.repeat(values, rle["counts"])
    if flat.size != height * width:
        raise ValueError(f"the RLE's runs cover {flat.size} pixels, not {height} x {width}")
    return flat.reshape((height, width), order="F")


ARROW_SCALARS = {
    "bool": "bool_",
    "float32": "float32",
    "float64": "float64",
    "int64": "int64",
    "string": "string",
}


def data_schema(pa: Any, feats: dict[str, dict[str, Any]]) -> Any:
    """The data files' columns, typed as LeRobot's loader casts them (``datasets`` features:
    a scalar for shape (1,), a fixed-size list for a vector, a {bytes, path} struct for an image)."""
    fields = []
    for key, ft in feats.items():
        if ft["dtype"] == "video":
            continue
        if ft["dtype"] == "image":
            fields.append(pa.field(key, pa.struct([("bytes", pa.binary()), ("path", pa.string())])))
            continue
        scalar = getattr(pa, ARROW_SCALARS[ft["dtype"]])()
        fields.append(pa.field(key, scalar if ft["shape"] == [1] else pa.list_(scalar, ft["shape"][0])))
    return pa.schema(fields)

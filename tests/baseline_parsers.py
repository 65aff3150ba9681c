"""Re-implementations of how each baseline's public code reads its inputs, for round-trip tests.

Written from the baselines' repositories (cited per function), independently of
``d2a_bench.cases.formats``: a test writes a case with our exporter and reads it back
with these, so a mistake in our reading of a baseline's conventions shows up as a
point that lands elsewhere. cv2 and scipy are not used: where a baseline calls them,
the operation is the identity on our files (said where it happens) or written out.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

CANVAS = 256


def _ints_from_txt(path: Path) -> list[tuple[int, int]]:
    return [(int(x), int(y)) for x, y in (line.strip().split(",") for line in path.read_text().splitlines())]


def _take(points: list, video_len: int) -> list:
    # read_points_from_list / read_points: subsample when longer, then truncate
    if len(points) > video_len:
        points = points[:: len(points) // video_len]
    return points[:video_len]


def _insert_points(points: list, frames: int) -> list:
    """process_points (Tora sat/app.py, MotionCtrl gradio_utils/traj_utils.py)."""
    if len(points) < 2:
        raise AssertionError("a single point: the baselines fall back to the canvas centre")
    if len(points) >= frames:
        skip = len(points) // frames
        return points[::skip][: frames - 1] + points[-1:]
    insert_num = frames - len(points)
    interval = len(points) - 1
    counts = [insert_num // interval + (1 if i < insert_num % interval else 0) for i in range(interval)]
    res: list = []
    for i in range(interval):
        (x0, y0), (x1, y1) = points[i], points[i + 1]
        n = counts[i]
        inserted = [
            [int(x0 + (j + 1) / (n + 1) * (x1 - x0)), int(y0 + (j + 1) / (n + 1) * (y1 - y0))]
            for j in range(n)
        ]
        res += [list(points[i]), *inserted]
    return [*res, list(points[-1])]


def tora_points(folder: Path, video_w: int, video_h: int, num_frames: int = 49) -> np.ndarray:
    """Tora's process_traj on trajectory.txt: points in pixels of a video_w x video_h video."""
    points = _insert_points(_take(_ints_from_txt(folder / "trajectory.txt"), num_frames), num_frames)
    return np.array([[int(video_w * x / CANVAS), int(video_h * y / CANVAS)] for x, y in points], np.float64)


def motionctrl_app_points(folder: Path) -> np.ndarray:
    """MotionCtrl's app: read_points (256 canvas, 16) -> x4 to its 1024 range -> process_traj back to 256."""
    points = _take(_ints_from_txt(folder / "trajectory.txt"), 16)
    points = [[int(1024 * x / 256), int(1024 * y / 256)] for x, y in points]  # get_provided_traj
    points = _insert_points(points, 16)
    return np.array([[int(256 * x / 1024), int(256 * y / 1024)] for x, y in points], np.float64)


def motionctrl_cli_flow(folder: Path, name: str) -> np.ndarray:
    """motionctrl_inference.load_trajs: ``cond_dir/trajectories/<name>.npy``, (t,h,w,c) -> (c,t,h,w)."""
    flow = np.load(folder / "trajectories" / f"{name}.npy")
    return np.transpose(flow, (3, 0, 1, 2))


def motionctrl_flow_points(flow_cthw: np.ndarray) -> dict[int, tuple[int, int]]:
    """Where MotionCtrl's get_flow put each displacement: the blur's peak in frame i+1 is point i.

    Only frames whose point moves carry a displacement; a still point leaves its frame at zero.
    """
    magnitude = np.hypot(flow_cthw[0], flow_cthw[1])
    out = {}
    for i in range(flow_cthw.shape[1] - 1):
        frame = magnitude[i + 1]
        if frame.max() > 0:
            y, x = np.unravel_index(int(np.argmax(frame)), frame.shape)
            out[i] = (int(x), int(y))
    return out


def draganything_points(folder: Path) -> tuple[np.ndarray, tuple[int, int]]:
    """DragAnything demo.py get_condition: points at its 576x320, from pixels of demo.jpg."""
    width, height = Image.open(folder / "demo.jpg").size  # validation_image.size
    size = (576, 320)  # args["width"], args["height"]: it always resizes to these
    data = json.loads((folder / "demo.json").read_text())
    (ann,) = data.values()
    assert (folder / ann["mask_name"]).is_file()
    pts = [[int(x / width * size[0]), int(y / height * size[1])] for x, y in ann["trajectory"]]
    return np.array(pts, np.float64), size


def levitor_inputs(folder: Path) -> tuple[np.ndarray, tuple[int, int]]:
    """LeviTor Drag.run: int() of the points, PCHIP to 16 (the identity at 16 knots), the size assert.

    Returns the (16, 3) points [x, y, d] and the image size it checked against its
    --width 288 --height 512 defaults.
    """
    image = np.asarray(Image.open(folder / "first_frame.png"))
    height, width = image.shape[:2]
    assert (width, height) == (288, 512), "Drag.run asserts width == args.width and height == args.height"
    mask = np.asarray(Image.open(folder / "mask.png"))
    assert mask.shape == (512, 288)
    points = json.loads((folder / "control_points.json").read_text())["points"]
    # resized_all_points = [[int(e1[0]), int(e1[1])] ...] then depth appended; interpolate_trajectory
    # with PchipInterpolator over linspace(0, 1, 16) evaluated at the same 16 instants returns the knots.
    return np.array([[int(x), int(y), float(d)] for x, y, d in points], np.float64), (width, height)


def videox_fun_samples(metadata: Path, data_root: Path, stride: int, n_frames: int) -> list[dict]:
    """VideoX-Fun ImageVideoDataset.get_batch and its bucket sampler on our metadata.json.

    Per entry: the joined path (os.path.join(data_root, file_path)), the frame indices it
    samples from the video (batch_index, with video_length_drop_start 0 and end 1, the
    defaults) and the (width, height) the sampler reads without opening the file.
    """
    import av

    out = []
    for entry in json.loads(metadata.read_text()):
        assert entry.get("type", "image") == "video"
        path = data_root / entry["file_path"]
        with av.open(str(path)) as container:
            length = sum(1 for _ in container.decode(video=0))
        min_n = min(n_frames, int(length * (1.0 - 0.0) // stride))
        clip = min(length, (min_n - 1) * stride + 1)
        index = np.linspace(0, clip - 1, min_n, dtype=int)
        out.append(
            {
                "path": path,
                "text": entry["text"],
                "indices": index.tolist(),
                "size": (int(entry["width"]), int(entry["height"])),
            }
        )
    return out

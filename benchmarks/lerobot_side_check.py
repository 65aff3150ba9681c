"""LeRobot's own loader on a d2a-bench export, run in an environment that has LeRobot.

LeRobot pins an older torch than d2a-bench (and the ``lerobot-dataset`` package needs a
torchvision whose only wheels here are CUDA builds), so this script imports nothing of
d2a-bench: it needs numpy, torch and LeRobot (``lerobot`` or ``lerobot-dataset``'s
``ledataset``). It loads the export with ``LeRobotDataset``, iterates a ``DataLoader`` over
every frame and compares each with the arrays d2a-bench wrote from its own files
(``benchmarks/bench_lerobot_export.py --expected``), then prints one JSON report.

    SIDE/bin/python benchmarks/lerobot_side_check.py --root EXPORT --repo-id d2a/pickplace \\
        --expected expected.npz
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import json
import time

import numpy as np


def _loader() -> tuple[type, str]:
    for module, dist in (
        ("lerobot.datasets.lerobot_dataset", "lerobot"),
        ("ledataset.datasets.lerobot_dataset", "lerobot-dataset"),
    ):
        try:
            return importlib.import_module(module).LeRobotDataset, dist
        except ImportError:
            continue
    raise SystemExit("neither lerobot nor lerobot-dataset is importable here")


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


RGB = "observation.images.rgb"


def _decode_rle(text: str) -> np.ndarray:
    """A mask of the export's ``object.mask_rle`` (COCO's uncompressed RLE in JSON, column-major)."""
    rle = json.loads(text)
    values = np.arange(len(rle["counts"])) % 2 == 1
    return np.repeat(values, rle["counts"]).reshape(rle["size"], order="F")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", required=True, help="the export's folder (OUT/REPO_ID)")
    parser.add_argument("--repo-id", required=True)
    parser.add_argument("--expected", required=True, help="d2a-bench's arrays of the same frames (.npz)")
    parser.add_argument("--video-backend", default="pyav", help="LeRobot's video decoder (default pyav)")
    parser.add_argument("--batch", type=int, default=64)
    args = parser.parse_args()

    import torch

    dataset_class, dist = _loader()
    expected = np.load(args.expected)
    start = time.monotonic()
    ds = dataset_class(args.repo_id, root=args.root, video_backend=args.video_backend)
    loaded_s = time.monotonic() - start
    loader = torch.utils.data.DataLoader(ds, batch_size=args.batch, shuffle=False, num_workers=0)
    keys = ("state", "action", "rgb", "depth", "mask", "index")
    got: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    tasks: list[str] = []
    for batch in loader:
        got["state"].append(batch["observation.state"].numpy())
        got["action"].append(batch["action"].numpy())
        got["rgb"].append(batch[RGB].numpy())
        got["depth"].append(batch["observation.images.depth"].numpy())
        got["mask"].append(np.stack([_decode_rle(text) for text in batch["object.mask_rle"]]))
        got["index"].append(batch["index"].numpy())
        tasks += list(batch["task"])
    iterated_s = time.monotonic() - start - loaded_s
    arrays = {k: np.concatenate(v) for k, v in got.items()}
    if len(arrays["index"]) != expected["state"].shape[0]:
        print(
            json.dumps(
                {"reader": dist, "frames": len(ds), "frames_expected": int(expected["state"].shape[0])}
            )
        )
        raise SystemExit(1)
    # LeRobot's transform makes float tensors of the parquet's lists: float32, whatever was stored
    # (the export keeps float64), so the state is compared at the precision the loader returns.
    state_expected = expected["state"].astype(arrays["state"].dtype)
    rgb = np.rint(arrays["rgb"] * 255.0).astype(np.int16).transpose(0, 2, 3, 1)  # (F, H, W, 3) 0..255
    depth = np.rint(arrays["depth"] * 255.0).astype(np.int16).transpose(0, 2, 3, 1)  # (F, H, W, 3) levels
    mask = arrays["mask"]
    # The normaliser's statistics must describe what the loader returns (LeRobot pools per-episode
    # statistics over every frame of these short episodes, so the figures must agree to rounding).
    stats = ds.meta.stats
    stats_error = {
        key: float(
            max(
                np.abs(np.asarray(stats[key]["mean"]).reshape(-1) - values.mean(axis=(0, 2, 3))).max(),
                np.abs(np.asarray(stats[key]["std"]).reshape(-1) - values.std(axis=(0, 2, 3))).max(),
            )
        )
        for key, values in (("observation.images.depth", arrays["depth"]), (RGB, arrays["rgb"]))
    }
    task_of = [str(t) for t in expected["tasks"]]
    report = {
        "reader": dist,
        "versions": {
            d: _version(d) for d in (dist, "torch", "torchvision", "datasets", "av", "pyarrow", "numpy")
        },
        "video_backend": args.video_backend,
        "episodes": int(ds.num_episodes),
        "frames": len(ds),
        "frames_expected": int(expected["state"].shape[0]),
        "index_in_order": bool(np.array_equal(arrays["index"].reshape(-1), np.arange(len(ds)))),
        "state_frames_differing": int((arrays["state"] != state_expected).any(axis=1).sum()),
        "action_frames_differing": int((arrays["action"] != expected["action"]).any(axis=1).sum()),
        "depth_pixels_differing": int((depth != expected["depth"]).any(axis=-1).sum()),
        "mask_pixels_differing": int((mask != expected["mask"]).sum()),
        "stats_error_vs_loaded": stats_error,
        "rgb_max_abs_vs_dataset": int(np.abs(rgb - expected["rgb"]).max()),
        "tasks_differing": sum(a != b for a, b in zip(tasks, task_of, strict=True)),
        "state_dtype": str(arrays["state"].dtype),
        "depth_dtype_as_loaded": str(arrays["depth"].dtype),
        "depth_shape_as_loaded": list(arrays["depth"].shape[1:]),
        "depth_range_as_loaded": [float(arrays["depth"].min()), float(arrays["depth"].max())],
        "load_s": round(loaded_s, 2),
        "iterate_s": round(iterated_s, 2),
    }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()

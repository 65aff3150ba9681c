"""Runs LeviTor's own inference on one exported d2a-bench case, without its gradio UI.

d2a-bench copies this file into every case's ``levitor/`` folder as ``run_levitor.py``.
Run it from the root of a LeviTor checkout, in LeviTor's environment (CUDA, its weights):

    python CASE/levitor/run_levitor.py --out VIDEOS/CASE_ID [--depth-map case|estimate] -- \\
        --pretrained_model_name_or_path SVD_DIR --sam_path SAM.pth --depthanything_path DA.pth \\
        [LeviTor's other arguments]

``gradio_demo/gradio_run.py`` builds its UI at import time, so this script executes the
module's source up to its ``with gr.Blocks() as demo:`` line (arguments, SAM, Depth
Anything, the ``Drag`` class: LeviTor's code, unchanged), then does what the UI's
buttons would: sets the global ``depth_for_3D_initial`` (``case``: from the case's own
first depth frame, ``depth_for_3D.npy``, the scale the control points were converted
with; ``estimate``: from LeviTor's Depth Anything as its upload step computes it, and
the control points' depths shifted so that the first one matches the map at the
object), registers the object mask as the selected SAM mask, and calls
``Drag("cuda:0", args, 16).run(...)`` with the 16 control points. The frames its
pipeline returns are written to ``--out``/rgb.mp4.

This file imports nothing from d2a-bench: it runs where LeviTor is installed.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import random
import sys
import types
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent
UI_LINE = "with gr.Blocks() as demo:"


def levitor_namespace(root: Path, levitor_args: list[str]) -> dict:
    """LeviTor's gradio_run.py run up to its UI: its globals, ``args`` parsed from ``levitor_args``."""
    path = root / "gradio_demo" / "gradio_run.py"
    if not path.is_file():
        raise SystemExit(
            f"{path} not found: run this from the root of a LeviTor checkout (or pass --levitor)"
        )
    source = path.read_text()
    head, found, _ = source.partition(UI_LINE)
    if not found:
        raise SystemExit(f"{path}: no '{UI_LINE}' line; this driver was written for LeviTor's gradio_run.py")
    sys.argv = [str(path), *levitor_args]
    sys.path.insert(0, str(root))
    os.chdir(root)  # gradio_run.py puts os.getcwd() on sys.path and reads relative paths
    # Names its functions use that the part before the UI may not import itself.
    namespace: dict = {"__name__": "levitor_gradio_run", "__file__": str(path)}
    namespace.update(json=json, random=random, logger=logging.getLogger("LeviTor"))
    exec(compile(head, str(path), "exec"), namespace)
    return namespace


def estimated_depth(namespace: dict, image_path: Path) -> np.ndarray:
    """depth_for_3D_initial as LeviTor's upload step computes it (Depth Anything, uint8, inverted)."""
    import cv2

    args = namespace["args"]
    bgr = cv2.imread(str(image_path))
    if bgr is None:
        raise SystemExit(f"{image_path}: not an image OpenCV can read")
    image = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    depth = namespace["depth_anything"].infer_image(image, args.input_size)
    depth = ((depth - depth.min()) / (depth.max() - depth.min()) * 255.0).astype(np.uint8)
    with np.errstate(divide="ignore"):
        out = 1.0 / depth
    out[np.isinf(out)] = 1.0
    return out


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ours, levitor_args = (
        (argv[: argv.index("--")], argv[argv.index("--") + 1 :]) if "--" in argv else (argv, [])
    )
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for rgb.mp4 (VIDEOS/<case id>)")
    parser.add_argument("--levitor", default=".", help="LeviTor checkout (default: the current folder)")
    parser.add_argument("--depth-map", choices=("case", "estimate"), default="case")
    parser.add_argument("--control-scale", type=float, default=1.0, help="the app's Control Scale (1.0)")
    parser.add_argument("--motion-bucket", type=int, default=100, help="the app's Motion Bucket (100)")
    parser.add_argument("--points-num", default="1", help="the app's points-number scale ('1')")
    parser.add_argument("--fps", type=float, default=7.0, help="frame rate written into rgb.mp4")
    args = parser.parse_args(ours)
    out = Path(args.out).resolve()

    doc = json.loads((HERE / "control_points.json").read_text())
    points = doc["points"]
    image_path = HERE / "first_frame.png"
    mask = np.asarray(Image.open(HERE / "mask.png")) > 127

    ns = levitor_namespace(Path(args.levitor).resolve(), levitor_args)
    if args.depth_map == "case":
        depth = np.load(HERE / "depth_for_3D.npy").astype(np.float64)
    else:
        depth = estimated_depth(ns, image_path)
        x0, y0, d0 = points[0]
        shift = float(depth[int(y0), int(x0)]) - d0
        points = [[x, y, d + shift] for x, y, d in points]
    ns["depth_for_3D_initial"] = depth
    # The UI keeps SAM's three candidate masks per selected object and uses the second.
    ns["masks_selected"] = [np.stack([mask, mask, mask])]
    frames: list = []
    keep = ns.get("export_to_gif")

    def capture(video_frames, path, fps):  # run() ends by exporting its frames to a GIF
        frames.extend(np.asarray(f) for f in video_frames)
        if keep is not None:
            keep(video_frames, path, fps)

    ns["export_to_gif"] = capture
    tracks = types.SimpleNamespace(constructor_args={"value": [[[int(x), int(y)] for x, y, _ in points]]})
    depth_input = repr([[float(d) for _, _, d in points]])
    drag = ns["Drag"]("cuda:0", ns["args"], len(points))
    drag.run(str(image_path), tracks, args.control_scale, args.motion_bucket, depth_input, args.points_num)
    if not frames:
        raise SystemExit("LeviTor's run() returned no frames")
    write_video(out / "rgb.mp4", np.stack(frames).astype(np.uint8), args.fps)
    print(f"{len(frames)} frames {frames[0].shape[1]}x{frames[0].shape[0]} -> {out / 'rgb.mp4'}")
    return 0


def write_video(path: Path, frames: np.ndarray, fps: float) -> None:
    """(T, H, W, 3) uint8 to H.264 with PyAV when installed, else torchvision (LeviTor's own writer)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        import av
    except ImportError:
        import torch
        import torchvision

        torchvision.io.write_video(str(path), torch.from_numpy(frames), fps=fps, options={"crf": "10"})
        return
    from fractions import Fraction

    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1000))
        stream.width, stream.height, stream.pix_fmt = frames.shape[2], frames.shape[1], "yuv420p"
        stream.options = {"crf": "10"}
        for frame in frames:
            container.mux(stream.encode(av.VideoFrame.from_ndarray(frame, format="rgb24")))
        container.mux(stream.encode())


if __name__ == "__main__":
    sys.exit(main())

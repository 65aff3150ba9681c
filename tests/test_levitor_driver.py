"""The LeviTor driver runs a LeviTor-shaped gradio_run.py without its UI and feeds Drag.run our case.

LeviTor itself needs CUDA, SAM and Depth Anything; the stand-in below has the structure
the driver relies on (module-level argument parsing and globals, a ``Drag`` class with
LeviTor's ``run`` signature, ``export_to_gif`` at the end of ``run``, the UI after a
``with gr.Blocks() as demo:`` line) and records what it was given.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from d2a_bench.cases.formats import write_formats
from d2a_bench.conditioning.case import case_from_episode
from d2a_bench.dataset.reader import iter_episodes
from d2a_bench.video import read_mp4

FAKE_GRADIO_RUN = """
import argparse, ast, json, os, sys
import numpy as np
from PIL import Image
sys.path.insert(0, os.getcwd())
from utils import export_to_gif

parser = argparse.ArgumentParser()
parser.add_argument("--width", type=int, default=288)
parser.add_argument("--height", type=int, default=512)
parser.add_argument("--output_dir", type=str, default="gradio_demo/outputs")
parser.add_argument("--pretrained_model_name_or_path", type=str, required=True)
args = parser.parse_args()

depth_for_3D_initial = None
masks_selected = []

class Drag:
    def __init__(self, device, args, model_length):
        self.width, self.height, self.args, self.model_length = args.width, args.height, args, model_length

    def run(self, first_frame_path, tracking_points, controlnet_cond_scale, motion_bucket_id,
            depth_input, points_num):
        points = tracking_points.constructor_args["value"]
        depths = ast.literal_eval(depth_input)
        image = np.asarray(Image.open(first_frame_path))
        assert image.shape[1] == self.width and image.shape[0] == self.height
        mask = masks_selected[0][1]
        record = {
            "points": points, "depths": depths, "scale": controlnet_cond_scale, "bucket": motion_bucket_id,
            "points_num": float(points_num), "mask_sum": int(mask.sum()), "mask_shape": list(mask.shape),
            "depth_sum": float(np.sum(depth_for_3D_initial)), "argv": sys.argv[1:],
            "model_length": self.model_length,
        }
        os.makedirs(self.args.output_dir, exist_ok=True)
        with open(os.path.join(self.args.output_dir, "record.json"), "w") as f:
            json.dump(record, f)
        frames = []
        for x, y in points[0]:
            frame = np.zeros((self.height, self.width, 3), np.uint8)
            frame[max(y - 8, 0):y + 8, max(x - 8, 0):x + 8] = 255
            frames.append(Image.fromarray(frame))
        export_to_gif(frames, os.path.join(self.args.output_dir, "test_0"), 16)
        return "test_0"

with gr.Blocks() as demo:
    raise RuntimeError("the driver must not build the UI")
"""

FAKE_UTILS = """
def export_to_gif(frames, path, fps):
    frames[0].save(path + ".gif", save_all=True, append_images=frames[1:], duration=1000 // fps)
"""


@pytest.fixture()
def levitor_case(small_dataset, tmp_path):
    episode = next(iter_episodes(small_dataset))
    case = case_from_episode(episode, "case_0000")[0]
    (tmp_path / "case").mkdir()
    write_formats(case, tmp_path / "case", ["levitor"])
    root = tmp_path / "LeviTor"
    (root / "gradio_demo").mkdir(parents=True)
    (root / "gradio_demo" / "gradio_run.py").write_text(FAKE_GRADIO_RUN)
    (root / "utils.py").write_text(FAKE_UTILS)
    return case, tmp_path / "case" / "levitor", root


def test_driver_feeds_drag_run_the_case_and_writes_the_video(levitor_case, tmp_path):
    """Points, depths, mask and depth map reach Drag.run as the UI would pass them; rgb.mp4 has its frames."""
    case, folder, root = levitor_case
    out = tmp_path / "videos" / case.case_id
    cmd = [
        sys.executable,
        str(folder / "run_levitor.py"),
        "--out",
        str(out),
        "--",
        "--pretrained_model_name_or_path",
        "SVD",
    ]
    done = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    record = json.loads((root / "gradio_demo" / "outputs" / "record.json").read_text())
    points = json.loads((folder / "control_points.json").read_text())["points"]
    assert record["points"] == [[[int(x), int(y)] for x, y, _ in points]]
    np.testing.assert_allclose(record["depths"], [[d for _, _, d in points]])
    assert record["argv"] == ["--pretrained_model_name_or_path", "SVD"]
    assert (record["scale"], record["bucket"], record["points_num"], record["model_length"]) == (
        1.0,
        100,
        1.0,
        16,
    )
    mask = np.asarray(__import__("PIL.Image").Image.open(folder / "mask.png")) > 127
    assert record["mask_shape"] == [512, 288] and record["mask_sum"] == int(mask.sum()) > 0
    np.testing.assert_allclose(
        record["depth_sum"], float(np.load(folder / "depth_for_3D.npy").sum()), rtol=1e-6
    )
    video = read_mp4(out / "rgb.mp4")
    assert video.shape == (16, 512, 288, 3)
    x, y, _ = points[5]
    assert video[5, int(y), int(x)].mean() > 200 and video[5, 5, 5].mean() < 30


def test_driver_refuses_a_folder_that_is_not_levitor(levitor_case, tmp_path):
    """Run outside a LeviTor checkout, the driver says where it looked."""
    _, folder, _ = levitor_case
    done = subprocess.run(
        [sys.executable, str(folder / "run_levitor.py"), "--out", str(tmp_path / "o")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode != 0
    assert "gradio_demo/gradio_run.py not found" in done.stderr

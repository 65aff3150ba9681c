"""MotionCtrl's object-motion input: flow arrays for its command line, the canvas txt for its app.

Object-motion control (OMCM) exists only in MotionCtrl's VideoCrafter text-to-video
branch (``main``): its SVD branch controls camera motion only, and no branch takes a
first frame with an object trajectory. Its command line
(``main/evaluation/motionctrl_inference.py --condtype object_motion --cond_dir DIR``)
reads ``DIR/trajectories/<name>.npy`` for the names in ``omom_prompt_traj``
(``main/evaluation/motionctrl_prompts_camerapose_trajs.py``) and permutes each array
from (t, h, w, c) to (c, t, h, w). The array is what its ``process_traj`` builds from
16 canvas points: zeros of shape (16, 256, 256, 2) float32; for i in 0..14 the
displacement ``p[i+1] - p[i]`` is written at pixel ``p[i]`` of frame ``i + 1`` (x in
channel 0, y in channel 1), and frames 1..15 are blurred with a normalised isotropic
Gaussian, 99x99, sigma 10, through ``cv2.filter2D`` (reflect-101 borders). The txt
file is read only by its gradio app.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from d2a_bench.cases.formats.common import CANVAS, canvas_txt_doc, write_canvas_txt, write_readme
from d2a_bench.cases.io import write_png
from d2a_bench.conditioning.case import Case

FRAMES = 16
KERNEL_SIZE = 99
KERNEL_SIGMA = 10.0


@cache
def _blur_matrix(n: int = CANVAS) -> NDArray[np.float64]:
    """(n, n) matrix B with ``B @ row`` = a 1-D Gaussian correlation with reflect-101 borders.

    The 2-D kernel exp(-(x^2 + y^2) / 2 sigma^2) / sum is separable, so blurring an
    image is ``B @ image @ B.T``: the same numbers as cv2.filter2D up to float rounding.
    """
    half = KERNEL_SIZE // 2
    taps = np.arange(-half, half + 1, dtype=np.float64)
    g = np.exp(-0.5 * taps**2 / KERNEL_SIGMA**2)
    g /= g.sum()
    b = np.zeros((n, n))
    for i in range(n):
        for k, weight in zip(taps.astype(int), g, strict=True):
            j = i + k
            while j < 0 or j >= n:  # reflect-101: ... 2 1 | 0 1 2 ... n-2 n-1 | n-2 ...
                j = -j if j < 0 else 2 * (n - 1) - j
            b[i, j] += weight
    return b


def flow_array(points: list[tuple[int, int]]) -> NDArray[np.float32]:
    """MotionCtrl's (16, 256, 256, 2) float32 flow for 16 integer points of the 256 canvas."""
    if len(points) != FRAMES:
        raise ValueError(f"MotionCtrl's flow takes {FRAMES} points, got {len(points)}")
    flow = np.zeros((FRAMES, CANVAS, CANVAS, 2), np.float32)
    for i in range(FRAMES - 1):
        (x0, y0), (x1, y1) = points[i], points[i + 1]
        flow[i + 1, y0, x0] = (x1 - x0, y1 - y0)
    b = _blur_matrix()
    for i in range(1, FRAMES):
        for c in range(2):
            flow[i, :, :, c] = (b @ flow[i, :, :, c].astype(np.float64) @ b.T).astype(np.float32)
    return flow


def write(case: Case, folder: Path, frames: int) -> None:
    points = write_canvas_txt(case, folder, frames)
    (folder / "trajectories").mkdir(exist_ok=True)
    np.save(folder / "trajectories" / f"{case.case_id}.npy", flow_array(points))
    write_png(folder / "first_frame.png", case.first_rgb)
    (folder / "prompt.txt").write_text(case.prompt + "\n")
    doc = {"prompts": [case.prompt], "trajs": [case.case_id]}
    (folder / "omom_prompt_traj.json").write_text(json.dumps(doc, indent=1) + "\n")
    write_readme(
        folder,
        f"""MotionCtrl (object motion) inputs for d2a-bench case {case.case_id}.

Object-motion control exists only in MotionCtrl's VideoCrafter text-to-video branch (main):
it generates from the prompt alone and IGNORES the first frame (first_frame.png is here for
reference only); its SVD branch controls camera motion only.

trajectories/{case.case_id}.npy: what its command line reads, a (16, 256, 256, 2) float32 flow
built as its process_traj builds it from the 16 canvas points of trajectory.txt (displacement
p[i+1] - p[i] at pixel p[i] of frame i+1, x then y, frames 1..15 blurred by a 99x99 Gaussian,
sigma 10). Run it from MotionCtrl's repository with
  python main/evaluation/motionctrl_inference.py --condtype object_motion --cond_dir <this folder> ...
after setting omom_prompt_traj in main/evaluation/motionctrl_prompts_camerapose_trajs.py to
omom_prompt_traj.json (prompts and trajectory names; or merge the files of several cases into
one cond_dir/trajectories folder and list them all).
{canvas_txt_doc(case, frames)} (read only by its gradio app.)
prompt.txt: the text prompt (pixel coordinates of the {case.width}x{case.height} frame).
It makes 16 frames at its --height/--width: score them with
`d2a-bench evaluate --method external --videos VIDEOS --resample --out RESULTS`.""",
    )

"""DragAnything's input: ``demo.jpg``, a mask and ``demo.json``.

Its ``demo.py`` always resizes ``demo.jpg`` to 576x320 (``args["width"]``,
``args["height"]``) and maps each trajectory point with
``int(x / original_w * 576)``, ``int(y / original_h * 320)``: the points are in
pixels of ``demo.jpg``, whatever its size. It generates ``frame_number`` = 20
frames, one per point.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

from d2a_bench.cases.formats.common import write_readme
from d2a_bench.cases.io import write_png
from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.trajectory_ops import resample

FRAMES = 20
SIZE = (576, 320)
"""(width, height) DragAnything resizes every input to."""


def write(case: Case, folder: Path, frames: int) -> None:
    q = resample(case.trajectory, frames)
    Image.fromarray(case.first_rgb).save(folder / "demo.jpg", quality=95)
    write_png(folder / "mask_1.png", case.mask.astype(np.uint8) * 255)
    traj = [[round(x), round(y)] for x, y in q[:, :2]]
    (folder / "demo.json").write_text(json.dumps({"1": {"mask_name": "mask_1.png", "trajectory": traj}}))
    write_readme(
        folder,
        f"""DragAnything inputs for d2a-bench case {case.case_id}.
demo.jpg: the first frame ({case.width}x{case.height}); mask_1.png: the object (255 = object).
demo.json: {{"1": {{"mask_name": "mask_1.png", "trajectory": [[x, y], ...]}}}}, {frames} points, one per
generated frame, integers in pixels of demo.jpg (origin top-left, x right, y down).
DragAnything always resizes demo.jpg to {SIZE[0]}x{SIZE[1]} and maps the points with
int(x / {case.width} * {SIZE[0]}), int(y / {case.height} * {SIZE[1]}); its pipeline's {frames} frames come out
at {SIZE[0]}x{SIZE[1]}, a non-uniform stretch of this square frame (demo.py's GIF shows them resized back
beside the condition images: save the pipeline's frames as rgb.mp4 instead). Score them with
`d2a-bench evaluate --method external --videos VIDEOS --resample --resample-aspect stretch --out RESULTS`
(stretch undoes DragAnything's own resize).""",
    )

"""LeviTor's input: a 288x512 first frame, its object mask and 3-D control points on its depth scale.

LeviTor's inference (``gradio_demo/gradio_run.py``) resizes the first frame to
``--width 288 --height 512`` (bilinear) and asserts that size before it runs; the
points are pixels of that frame. Its depth is its own: Depth Anything's relative
disparity of the first frame, min-max normalised to 0..255, cast to uint8 and
inverted (``1 / value``, and 1 where the value is 0), so 1/255 is the nearest pixel
and 1 the farthest; a control point's depth is on that scale and its change along
the track moves the object's point cloud in z.

We convert ours the same way from the first frame's planar depth ``z``: the
disparity ``1 / z`` is normalised by the first frame's smallest and largest
disparity (over the pixels that see geometry), giving ``v = 255 * (1/z - lo) /
(hi - lo)`` and LeviTor depth ``1 / v``. For the map (``depth_for_3D.npy``) ``v`` is
cast to uint8 as LeviTor does; for the control points it stays fractional (the
app takes typed decimals), and a point nearer than any first-frame pixel gets
``v > 255`` rather than being clipped. The driver ``run_levitor.py`` beside the files
feeds LeviTor's own ``Drag.run`` the image, mask and points without the gradio UI.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from d2a_bench.cases.formats.common import first_frame_resized, mask_resized, resized_points, write_readme
from d2a_bench.cases.io import write_png
from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.trajectory_ops import resample

FRAMES = 16
SIZE = (288, 512)
"""(width, height) of LeviTor's inference: its --width and --height defaults."""
DRIVER = Path(__file__).with_name("levitor_driver.py")
_FAR_M = 60.0
"""Depths at or beyond this see no geometry (65.535 m is the 'nothing' value of our depth files)."""


def disparity_range(first_depth_m: NDArray[np.floating]) -> tuple[float, float]:
    """(lo, hi): the first frame's smallest and largest disparity 1/z [1/m] over pixels with geometry."""
    z = first_depth_m[(first_depth_m > 0) & (first_depth_m < _FAR_M)]
    if z.size == 0:
        raise ValueError("the first depth frame sees no geometry")
    return float(1.0 / z.max()), float(1.0 / z.min())


def to_levitor_depth(z_m: NDArray[np.floating], lo: float, hi: float) -> NDArray[np.float64]:
    """Planar depth [m] to LeviTor's scale: 1 / (255 * (1/z - lo) / (hi - lo)), 1 where that is 0 or less."""
    v = 255.0 * (1.0 / np.asarray(z_m, np.float64) - lo) / (hi - lo)
    with np.errstate(divide="ignore"):
        return np.where(v > 0, 1.0 / np.maximum(v, 1e-12), 1.0)


def from_levitor_depth(d: NDArray[np.floating], lo: float, hi: float) -> NDArray[np.float64]:
    """The inverse of :func:`to_levitor_depth` (for values below 1): planar depth [m]."""
    v = 1.0 / np.asarray(d, np.float64)
    return 1.0 / (lo + v * (hi - lo) / 255.0)


def depth_map(case: Case) -> NDArray[np.float32]:
    """The first frame's depth as LeviTor's ``depth_for_3D_initial``, at its 288x512 size (nearest)."""
    from PIL import Image

    lo, hi = disparity_range(case.first_depth_m)
    z = np.asarray(
        Image.fromarray(case.first_depth_m.astype(np.float32)).resize(SIZE, Image.Resampling.NEAREST)
    )
    seen = (z > 0) & (z < _FAR_M)
    v = np.zeros(z.shape, np.float64)
    v[seen] = np.clip(255.0 * (1.0 / z[seen] - lo) / (hi - lo), 0, 255)
    v = v.astype(np.uint8)  # as LeviTor: depth.astype(np.uint8), then 1 / depth with inf -> 1
    out = np.ones(z.shape, np.float32)
    out[v > 0] = 1.0 / v[v > 0]
    return out


def control_points(case: Case, frames: int) -> list[list[float]]:
    """[x, y, d]: pixels of the 288x512 frame (integers) and depth on LeviTor's scale."""
    q = resample(case.trajectory, frames)
    z = case.depth_near_m + q[:, 2] * (case.depth_far_m - case.depth_near_m)
    d = to_levitor_depth(z, *disparity_range(case.first_depth_m))
    xy = resized_points(case, frames, SIZE)
    return [[x, y, round(float(di), 8)] for (x, y), di in zip(xy, d, strict=True)]


def write(case: Case, folder: Path, frames: int) -> None:
    write_png(folder / "first_frame.png", first_frame_resized(case, SIZE))
    write_png(folder / "mask.png", mask_resized(case, SIZE))
    np.save(folder / "depth_for_3D.npy", depth_map(case))
    lo, hi = disparity_range(case.first_depth_m)
    doc = {
        "points": control_points(case, frames),
        "frame_size": list(SIZE),
        "case_size": [case.width, case.height],
        "disparity_range_per_m": [lo, hi],
        "points_case": np.round(resample(case.trajectory, frames), 4).tolist(),
        "conventions": (
            f"points are [x, y, d] per generated frame: x, y integer pixels of first_frame.png "
            f"({SIZE[0]}x{SIZE[1]}, the case's frame resized; origin top-left, x right, y down); d on "
            "LeviTor's depth scale, 1 / (255 * (1/z - lo) / (hi - lo)) with z the planar depth [m] and "
            "[lo, hi] = disparity_range_per_m, the first frame's disparity range: small = near. "
            "points_case: the same instants as (x, y, d) of d2a-bench (case pixels, relative depth)"
        ),
    }
    (folder / "control_points.json").write_text(json.dumps(doc, indent=1) + "\n")
    shutil.copyfile(DRIVER, folder / "run_levitor.py")
    write_readme(
        folder,
        f"""LeviTor inputs for d2a-bench case {case.case_id}.
first_frame.png: the first frame resized to LeviTor's {SIZE[0]}x{SIZE[1]} (bilinear; its inference asserts
that size); mask.png: the object at that size (255 = object).
control_points.json: {frames} control points [x, y, d], one per generated frame: integer pixels of
first_frame.png and d on LeviTor's depth scale (1 / uint8-normalised disparity: 1/255 nearest, 1
farthest), converted from the first frame's depth map as its "conventions" say.
depth_for_3D.npy: the first frame's depth on that scale ({SIZE[1]}x{SIZE[0]} float32), what LeviTor computes
from Depth Anything, here from the case's own depth.
run_levitor.py: runs LeviTor's own Drag.run on these files without the gradio UI. From LeviTor's
repository root, in its environment:
  python <this folder>/run_levitor.py --out VIDEOS/{case.case_id} -- \\
      --pretrained_model_name_or_path ... --sam_path ... --depthanything_path ...
(the arguments after -- are LeviTor's own). It writes VIDEOS/{case.case_id}/rgb.mp4 ({FRAMES} frames at
{SIZE[0]}x{SIZE[1]}); score with `d2a-bench evaluate --method external --videos VIDEOS --resample
--resample-aspect stretch --out RESULTS` (stretch undoes the resize to {SIZE[0]}x{SIZE[1]}).""",
    )

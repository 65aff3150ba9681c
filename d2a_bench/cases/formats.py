"""The input formats of the paper's baselines, as their public inference code reads them.

Each format writes ``<case>/<name>/`` from a :class:`~d2a_bench.conditioning.case.Case`
and can read its own trajectory back the way the baseline does (for round-trip
tests). A README.txt beside the files states the conventions, since the
baselines' own files cannot carry comments.

- ``tora``: ``trajectory.txt``, one ``x,y`` integer pair per line on a 256x256
  canvas; Tora scales a point to the video with ``int(W * x / 256)`` and
  resamples the list to its frame count (49 for its CogVideoX model).
- ``motionctrl``: the same ``x,y`` text file on a 256x256 canvas, 16 points
  (MotionCtrl's object-motion trajectories).
- ``draganything``: ``demo.jpg`` (the first frame), ``mask_1.png`` and
  ``demo.json`` = ``{"1": {"mask_name": "mask_1.png", "trajectory": [[x, y], ...]}}``
  in pixels of ``demo.jpg``; one point per generated frame (20, its demo's count).
- ``levitor``: ``first_frame.png``, ``mask.png`` and ``control_points.json`` with
  16 points ``[x, y, d]``, d relative depth in [0, 1], smaller = nearer.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from d2a_bench.cases.io import write_png
from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.trajectory_ops import resample
from d2a_bench.errors import DatasetError, InvalidArgumentError

CANVAS = 256


@dataclass(frozen=True)
class BaselineFormat:
    """How one baseline wants its inputs."""

    name: str
    frames: int
    """Points per trajectory (the baseline's frame count)."""
    write: Callable[[Case, Path, int], None]
    read: Callable[[Path, int, int], NDArray[np.float64]]
    """(folder, width, height) -> trajectory in the case's pixels, as the baseline reads it."""
    summary: str


def _readme(folder: Path, text: str) -> None:
    (folder / "README.txt").write_text(text.strip() + "\n")


def _canvas_points(case: Case, frames: int) -> list[tuple[int, int]]:
    q = resample(case.trajectory, frames)
    return [(round(x * CANVAS / case.width), round(y * CANVAS / case.height)) for x, y in q[:, :2]]


def _write_canvas_txt(case: Case, folder: Path, frames: int, name: str) -> None:
    lines = [f"{x},{y}" for x, y in _canvas_points(case, frames)]
    (folder / "trajectory.txt").write_text("\n".join(lines) + "\n")
    write_png(folder / "first_frame.png", case.first_rgb)
    (folder / "prompt.txt").write_text(case.prompt + "\n")
    _readme(
        folder,
        f"""{name} inputs for d2a-bench case {case.case_id}.
trajectory.txt: {frames} lines "x,y", integers on a {CANVAS}x{CANVAS} canvas (origin top-left, x right,
y down); a point maps to the {case.width}x{case.height} video as x * {case.width} / {CANVAS},
y * {case.height} / {CANVAS}. One point per generated frame, evenly spaced in time over the episode.
first_frame.png: the first frame; prompt.txt: the text prompt (pixel coordinates of the
{case.width}x{case.height} frame).""",
    )


def _read_canvas_txt(folder: Path, width: int, height: int) -> NDArray[np.float64]:
    path = folder / "trajectory.txt"
    try:
        rows = [line.strip().split(",") for line in path.read_text().splitlines() if line.strip()]
        pts = [(int(x), int(y)) for x, y in rows]
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{path}: not a list of 'x,y' integers ({exc})") from exc
    # As Tora's process_traj and MotionCtrl's get_provided_traj do: int(W * x / 256).
    return np.array([[int(width * x / CANVAS), int(height * y / CANVAS)] for x, y in pts], dtype=np.float64)


def _write_tora(case: Case, folder: Path, frames: int) -> None:
    _write_canvas_txt(case, folder, frames, "Tora")


def _write_motionctrl(case: Case, folder: Path, frames: int) -> None:
    _write_canvas_txt(case, folder, frames, "MotionCtrl (object motion)")


def _write_draganything(case: Case, folder: Path, frames: int) -> None:
    q = resample(case.trajectory, frames)
    Image.fromarray(case.first_rgb).save(folder / "demo.jpg", quality=95)
    write_png(folder / "mask_1.png", case.mask.astype(np.uint8) * 255)
    traj = [[round(x), round(y)] for x, y in q[:, :2]]
    (folder / "demo.json").write_text(json.dumps({"1": {"mask_name": "mask_1.png", "trajectory": traj}}))
    _readme(
        folder,
        f"""DragAnything inputs for d2a-bench case {case.case_id}.
demo.jpg: the first frame ({case.width}x{case.height}); mask_1.png: the object (255 = object).
demo.json: {{"1": {{"mask_name": "mask_1.png", "trajectory": [[x, y], ...]}}}}, {frames} points, one per
generated frame, integers in pixels of demo.jpg (origin top-left, x right, y down); DragAnything
rescales them to its own resolution.""",
    )


def _read_draganything(folder: Path, width: int, height: int) -> NDArray[np.float64]:
    del width, height  # points are in pixels of demo.jpg, the case's own resolution
    path = folder / "demo.json"
    try:
        data = json.loads(path.read_text())
        # DragAnything: int(x / original_w * w) with w = original_w when no resize.
        return np.array([[int(x), int(y)] for x, y in data["1"]["trajectory"]], dtype=np.float64)
    except (OSError, ValueError, KeyError) as exc:
        raise DatasetError(f"{path}: not a DragAnything demo.json ({exc})") from exc


def _write_levitor(case: Case, folder: Path, frames: int) -> None:
    q = resample(case.trajectory, frames)
    write_png(folder / "first_frame.png", case.first_rgb)
    write_png(folder / "mask.png", case.mask.astype(np.uint8) * 255)
    doc = {
        "points": np.round(q, 3).tolist(),
        "width": case.width,
        "height": case.height,
        "conventions": "points are [x, y, d] per generated frame: x, y pixels of first_frame.png (origin "
        "top-left, x right, y down); d relative depth in [0, 1], smaller = nearer",
    }
    (folder / "control_points.json").write_text(json.dumps(doc, indent=1))
    _readme(
        folder,
        f"""LeviTor inputs for d2a-bench case {case.case_id}.
first_frame.png and mask.png (255 = object) select the object; control_points.json holds {frames}
control points [x, y, d] (pixels of the first frame; d = relative depth in [0, 1], smaller = nearer),
one per generated frame.""",
    )


def _read_levitor(folder: Path, width: int, height: int) -> NDArray[np.float64]:
    del width, height
    path = folder / "control_points.json"
    try:
        return np.asarray(json.loads(path.read_text())["points"], dtype=np.float64)
    except (OSError, ValueError, KeyError) as exc:
        raise DatasetError(f"{path}: not a control_points.json ({exc})") from exc


FORMATS: dict[str, BaselineFormat] = {
    "tora": BaselineFormat("tora", 49, _write_tora, _read_canvas_txt, "x,y text on a 256x256 canvas"),
    "draganything": BaselineFormat(
        "draganything", 20, _write_draganything, _read_draganything, "demo.jpg, mask and demo.json"
    ),
    "motionctrl": BaselineFormat(
        "motionctrl", 16, _write_motionctrl, _read_canvas_txt, "x,y text, 256 canvas"
    ),
    "levitor": BaselineFormat("levitor", 16, _write_levitor, _read_levitor, "mask + [x, y, d] points"),
}
"""Baseline name to its format; ``--format`` takes these names or ``all``."""


def parse_formats(names: list[str] | None) -> list[str]:
    """Validates ``--format`` values (repeatable or comma-separated; ``all`` = every baseline)."""
    wanted: list[str] = []
    for item in names or []:
        for name in (n.strip() for n in item.split(",")):
            if name == "all":
                wanted.extend(FORMATS)
            elif name in FORMATS:
                wanted.append(name)
            elif name:
                raise InvalidArgumentError(
                    f"unknown --format {name!r}; known formats: {', '.join(FORMATS)} (or all)"
                )
    return list(dict.fromkeys(wanted))


def write_formats(case: Case, case_folder: Path, names: list[str]) -> None:
    for name in names:
        fmt = FORMATS[name]
        folder = case_folder / name
        folder.mkdir(exist_ok=True)
        fmt.write(case, folder, fmt.frames)

"""Tora's input: a trajectory on the 256x256 canvas.

Tora's ``process_traj`` reads ``x,y`` integer lines, maps each to the video with
``int(W * x / 256)`` and resamples the list to its frame count (49 for its
CogVideoX model), so the file carries one point per generated frame.
"""

from __future__ import annotations

from pathlib import Path

from d2a_bench.cases.formats.common import canvas_txt_doc, write_canvas_txt, write_readme
from d2a_bench.cases.io import write_png
from d2a_bench.conditioning.case import Case

FRAMES = 49


def write(case: Case, folder: Path, frames: int) -> None:
    write_canvas_txt(case, folder, frames)
    write_png(folder / "first_frame.png", case.first_rgb)
    (folder / "prompt.txt").write_text(case.prompt + "\n")
    write_readme(
        folder,
        f"""Tora inputs for d2a-bench case {case.case_id}.
{canvas_txt_doc(case, frames)}
first_frame.png: the first frame; prompt.txt: the text prompt (pixel coordinates of the
{case.width}x{case.height} frame).
Tora generates {frames} frames at its own resolution (its CogVideoX model: 720x480): score them with
`d2a-bench evaluate --method external --videos VIDEOS --resample --resample-aspect A --out RESULTS`,
A the inverse of how this square frame was fitted to that size (stretch if it was resized, crop if
padded, letterbox if centre-cropped).""",
    )

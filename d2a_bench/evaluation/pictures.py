"""Side-by-side pictures of evaluated cases: reference | generated RGB | generated depth | replay."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.reference import depth_image
from d2a_bench.video import Video


def side_by_side_frames(case: Case, video: Video, replay_rgb: NDArray[np.uint8]) -> list[NDArray[np.uint8]]:
    """One (H, 4W, 3) frame per video frame; a method without depth gets a grey panel."""
    ref = case.references["trajectory_3d"]
    blank = np.full_like(ref, 96)
    frames = []
    for i in range(video.rgb.shape[0]):
        depth = blank if video.depth_m is None else depth_image(video.depth_m[i], case.depth)
        frames.append(
            np.concatenate([ref, video.rgb[i], depth, replay_rgb[min(i, len(replay_rgb) - 1)]], axis=1)
        )
    return frames


def side_by_side(path: Path, case: Case, video: Video, replay_rgb: NDArray[np.uint8]) -> Path:
    """Writes the side-by-side GIF of one case (reference | RGB | depth | replay)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    _gif(path, side_by_side_frames(case, video, replay_rgb), case.fps)
    return path


def _gif(
    path: Path, frames: list[NDArray[np.uint8]] | NDArray[np.uint8], fps: float, fast_palette: bool = False
) -> None:
    """An animated GIF, written atomically.

    Args:
        fast_palette: Each frame's palette by Pillow's fast octree, without dithering, in place of
            its default adaptive palette: about 10x faster to write and half the size on our
            videos, with banding on smooth gradients (mean error 3 levels against 1; the object's
            colours kept, which a median-cut palette drops). For the per-case fallbacks, which a
            browser shows only when it cannot play the MP4 beside them.
    """
    images = [Image.fromarray(np.asarray(f)) for f in frames]
    if fast_palette:
        octree, plain = Image.Quantize.FASTOCTREE, Image.Dither.NONE
        images = [im.quantize(255, method=octree, dither=plain) for im in images]
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")  # what a killed writer leaves is swept
    images[0].save(
        tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
    )
    tmp.replace(path)


def case_media(folder: Path, case: Case, video: Video, replay_rgb: NDArray[np.uint8]) -> None:
    """A case's files for the run's page: ``reference.png`` (the 3-D trajectory image), the
    generated and the replay videos as H.264 MP4 with a GIF of each as the fallback."""
    from d2a_bench.video import write_mp4

    folder.mkdir(parents=True, exist_ok=True)
    Image.fromarray(case.references["trajectory_3d"]).save(folder / "reference.png")
    for name, frames in (("generated", video.rgb), ("replay", replay_rgb)):
        tmp = folder / f".{name}.mp4.tmp-{os.getpid()}.mp4"  # the suffix tells the encoder its format
        write_mp4(tmp, np.asarray(frames), case.fps)
        tmp.replace(folder / f"{name}.mp4")
        _gif(folder / f"{name}.gif", frames, case.fps, fast_palette=True)

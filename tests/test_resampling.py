"""--resample: synthetic videos of other lengths and sizes, whose content is known, brought to a case."""

from __future__ import annotations

import json

import numpy as np
import pytest

from d2a_bench.methods.resampling import ResampleError, Resampling, resample_time


def _ramp(m: int, w: int, h: int) -> np.ndarray:
    """Frame k is uniform grey 200 * k / (m - 1)."""
    levels = np.linspace(0.0, 200.0, m)
    return np.broadcast_to(levels[:, None, None, None], (m, h, w, 3)).round().astype(np.uint8).copy()


def _marked(w: int, h: int, box: tuple[int, int, int, int], m: int = 16) -> np.ndarray:
    """m black frames with a white rectangle (x0, y0, x1, y1)."""
    video = np.zeros((m, h, w, 3), np.uint8)
    x0, y0, x1, y1 = box
    video[:, y0:y1, x0:x1] = 255
    return video


@pytest.mark.parametrize(("m", "w", "h"), [(16, 256, 256), (20, 64, 64), (49, 128, 128)])
def test_time_is_linear_and_keeps_the_ends(m, w, h):
    """16 and 20 frames to 49: frame i shows source time i*(M-1)/48, the ramp's grey at that time."""
    rgb, depth = Resampling().apply(_ramp(m, w, h), None, 49, (128, 128))
    assert rgb.shape == (49, 128, 128, 3) and rgb.dtype == np.uint8 and depth is None
    expected = 200.0 * np.arange(49) / 48
    np.testing.assert_allclose(rgb[:, 64, 64, 0], expected, atol=1.0)
    assert rgb[0, 0, 0, 0] == 0 and rgb[-1, 0, 0, 0] == 200


def test_time_blends_the_two_nearest_frames():
    """Between two source frames the output is their distance-weighted mean."""
    frames = np.array([[0.0], [10.0], [40.0]], np.float32)  # 3 frames of one value
    out = resample_time(frames, 5)  # times 0, 0.5, 1, 1.5, 2
    np.testing.assert_allclose(out[:, 0], [0.0, 5.0, 10.0, 25.0, 40.0])


def test_another_aspect_ratio_is_refused_without_a_choice():
    """A 288x512 video for a 128x128 case: refused, and the message names --resample-aspect."""
    with pytest.raises(ResampleError, match=r"288x512.*--resample-aspect stretch"):
        Resampling().apply(_ramp(16, 288, 512), None, 49, (128, 128))
    with pytest.raises(ValueError, match="--resample-aspect is one of"):
        Resampling("squash")


def test_stretch_undoes_a_resize_to_another_aspect():
    """LeviTor's 288x512: a mark at (25 %, 75 %) of the frame lands at (32, 96) of the 128x128 case."""
    video = _marked(288, 512, (72 - 9, 384 - 16, 72 + 9, 384 + 16))
    rgb, _ = Resampling("stretch").apply(video, None, 49, (128, 128))
    ys, xs = np.nonzero(rgb[10, :, :, 0] > 127)
    assert abs(xs.mean() - 32) < 1.0 and abs(ys.mean() - 96) < 1.0


def test_crop_keeps_the_centre_at_the_case_ratio():
    """DragAnything-like 576x320 whose input was letterboxed: the central 320x320 becomes the case."""
    video = _marked(576, 320, (128 + 160 - 10, 160 - 10, 128 + 160 + 10, 160 + 10), m=20)
    video[:, :, :100] = 255  # outside the central square: must be cut away
    rgb, _ = Resampling("crop").apply(video, None, 49, (128, 128))
    assert rgb.shape == (49, 128, 128, 3)
    ys, xs = np.nonzero(rgb[0, :, :, 0] > 127)
    assert abs(xs.mean() - 64) < 1.0 and abs(ys.mean() - 64) < 1.0 and xs.min() > 50


def test_letterbox_fits_the_whole_video_with_bars():
    """A 256x128 white video in a 128x128 case: rows 32..95 white, black bars above and below."""
    video = np.full((16, 128, 256, 3), 255, np.uint8)
    rgb, _ = Resampling("letterbox").apply(video, None, 49, (128, 128))
    column = rgb[5, :, 64, 0]
    assert (column[:31] == 0).all() and (column[33:95] == 255).all() and (column[97:] == 0).all()


def test_depth_follows_the_rgb():
    """A depth video is resampled alike, in float, and must match the RGB's frames and size."""
    depth = np.linspace(1.0, 2.5, 16, dtype=np.float32)[:, None, None] * np.ones((16, 64, 64), np.float32)
    _, out = Resampling().apply(_ramp(16, 64, 64), depth, 49, (128, 128))
    assert out is not None and out.shape == (49, 128, 128) and out.dtype == np.float32
    np.testing.assert_allclose(out[:, 7, 9], 1.0 + 1.5 * np.arange(49) / 48, atol=1e-5)
    with pytest.raises(ResampleError, match="depth video"):
        Resampling().apply(_ramp(16, 64, 64), depth[:10], 49, (128, 128))


def test_evaluate_external_resample_scores_baseline_shaped_videos(exported_with_videos, tmp_path):
    """16-frame 288x512 and 20-frame 576x320 videos of the first frame are scored with --resample
    --resample-aspect stretch; results.json records the resampling; without the aspect choice
    each case is an error that says what to add."""
    import shutil

    from PIL import Image

    from d2a_bench.cases.io import read_case
    from d2a_bench.cli import main
    from d2a_bench.video import write_mp4

    videos = tmp_path / "videos"
    videos.mkdir()
    shutil.copy(exported_with_videos / "cases.json", videos / "cases.json")
    for name, (frames, size) in {"case_0000": (16, (288, 512)), "case_0001": (20, (576, 320))}.items():
        case = read_case(exported_with_videos / name)
        frame = np.asarray(Image.fromarray(case.first_rgb).resize(size, Image.Resampling.BILINEAR))
        (videos / name).mkdir()
        write_mp4(videos / name / "rgb.mp4", np.repeat(frame[None], frames, 0), 8.0)
    argv = ["evaluate", "--method", "external", "--videos", str(videos), "--resample"]
    assert main([*argv, "--out", str(tmp_path / "refused")]) == 1  # every case errored: exit 1
    refused = json.loads((tmp_path / "refused" / "results.json").read_text())
    assert refused["n_errors"] == 2 and all("--resample-aspect" in c["error"] for c in refused["cases"])
    assert main([*argv, "--resample-aspect", "stretch", "--out", str(tmp_path / "r")]) == 0
    doc = json.loads((tmp_path / "r" / "results.json").read_text())
    assert doc["n_errors"] == 0 and doc["n_cases"] == 2
    assert doc["method_config"]["resample"]["aspect"] == "stretch"
    assert "not replaced" in doc["method_config"]["resample"]["first_frame"]

"""Path figures on known paths (HSD, nDTW, extent scores, lifting), the object-path figures of a
case, the wrong-object flag, and the figure registry."""

from __future__ import annotations

import numpy as np
import pytest

from d2a_bench.camera import project
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.metrics.figures import (
    FIGURES,
    Figure,
    figure,
    figures,
    mean_fields,
    paper_columns,
    register_figure,
    unregister_figure,
)
from d2a_bench.metrics.identity_tracker import IdentityTrack
from d2a_bench.metrics.object_path import (
    VIDEO_TRAJECTORY_KEYS,
    demo_hidden,
    found_after_hidden,
    found_while_hidden,
    replay_path_figures,
    video_path_figures,
    wrong_object_moved,
)
from d2a_bench.metrics.paths import dtw_per_step, extent, extent_score, hausdorff, lift, path_figures

K = np.array([[110.0, 0.0, 64.0], [0.0, 110.0, 64.0], [0.0, 0.0, 1.0]])


def test_hausdorff_is_symmetric_and_sees_either_paths_worst_point():
    line = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert hausdorff(line, line + np.array([0.0, 1.0])) == pytest.approx(1.0)
    # The one-sided distance from the short path is 0; the far point of the other path counts.
    assert hausdorff([[0.0, 0.0]], [[0.0, 0.0], [3.0, 4.0]]) == pytest.approx(5.0)
    assert hausdorff([[0.0, 0.0], [3.0, 4.0]], [[0.0, 0.0]]) == pytest.approx(5.0)


def test_dtw_forgives_pace_but_not_offset():
    path = np.stack([np.arange(5.0), np.zeros(5)], axis=1)
    slow = np.repeat(path, 2, axis=0)  # the same path at half the pace
    assert dtw_per_step(path, slow) == pytest.approx(0.0)
    assert dtw_per_step(path, path + np.array([0.0, 2.0])) == pytest.approx(2.0)
    # The L1 error of the same pair frame by frame would not be 0: pace matters to it.
    assert dtw_per_step(path, path[::-1]) > 1.0


def test_extent_scores_run_from_one_to_zero_and_a_still_reference_has_none():
    ref = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 0.0]])
    assert extent(ref) == pytest.approx(0.5)
    assert extent_score(0.0, ref) == 1.0
    assert extent_score(0.25, ref) == pytest.approx(0.5)
    assert extent_score(2.0, ref) == 0.0
    assert extent_score(0.1, np.zeros((4, 3))) is None
    keys = path_figures("traj3d", ref, ref, "m")
    assert keys == {
        "traj3d_hsd_m": 0.0,
        "traj3d_ndtw_m": 0.0,
        "traj3d_hsd_score": 1.0,
        "traj3d_ndtw_score": 1.0,
    }
    assert set(path_figures("traj", ref[:, :2], ref[:, :2], "px")) == {"traj_hsd_px", "traj_ndtw_px"}


def test_lift_inverts_the_projection():
    points = np.array([[0.1, -0.05, 0.9], [-0.2, 0.1, 1.3], [0.0, 0.0, 1.0]])
    from d2a_bench.camera import Intrinsics

    px, z = project(points, Intrinsics(110.0, 110.0, 64.0, 64.0, 128, 128), np.eye(4))
    assert np.allclose(lift(px, z, K), points)
    assert np.allclose(lift([[64.0, 64.0]], [2.0], K), [[0.0, 0.0, 2.0]])


def test_paths_with_nan_or_the_wrong_shape_are_refused():
    with pytest.raises(InvalidArgumentError, match="NaN"):
        hausdorff([[0.0, np.nan]], [[0.0, 0.0]])
    with pytest.raises(InvalidArgumentError, match="2 and 3 coordinates"):
        dtw_per_step([[0.0, 0.0]], [[0.0, 0.0, 0.0]])
    with pytest.raises(InvalidArgumentError, match="lift takes"):
        lift([[1.0, 2.0]], [1.0, 2.0], K)


def _track(points, found, others=(), others_found=(), size=128, held=None):
    """A track; by default each first-frame place is held while its track stays within 4 px."""
    n = len(points)
    pixels = np.zeros((n, size, size), bool)
    for t, (x, y) in enumerate(points):
        if found[t]:
            pixels[t, int(y) - 1 : int(y) + 2, int(x) - 1 : int(x) + 2] = True
    paths = np.concatenate([np.asarray(points, float)[None], np.asarray(others, float).reshape(-1, n, 2)])
    if held is None:
        held = (np.linalg.norm(paths - paths[:, :1], axis=-1) < 4).astype(float)
    return IdentityTrack(
        paths[0], np.asarray(found, bool), paths[1:], np.asarray(others_found, bool).reshape(-1, n), pixels,
        np.asarray(held, float),
    )  # fmt: skip


def _case_path(n=6):
    """A case trajectory q = (x, y, d) moving right and away, its 3-D form the video's must match."""
    x = np.linspace(40.5, 90.5, n)
    y = np.full(n, 60.5)
    d = np.linspace(0.2, 0.4, n)
    return np.stack([x, y, d], axis=1)


def test_a_perfect_video_path_scores_zero_error_and_full_scores():
    q = _case_path()
    track = _track(q[:, :2], [True] * len(q))
    near, far = 0.5, 2.0
    z = near + q[:, 2] * (far - near)
    depth = np.broadcast_to(z[:, None, None], (len(q), 128, 128)).astype(np.float32)
    out = video_path_figures(q, track, depth, K, near, far, 128)
    assert out["traj_l1_px"] == 0.0 and out["traj_hsd_px"] == 0.0 and out["traj_ndtw_px"] == 0.0
    assert out["traj3d_l1_m"] == pytest.approx(0.0, abs=1e-6)
    assert out["traj_depth_err_m"] == pytest.approx(0.0, abs=1e-6)
    assert out["traj3d_hsd_score"] == pytest.approx(1.0, abs=1e-5)
    assert out["traj3d_ndtw_score"] == pytest.approx(1.0, abs=1e-5)
    assert out["trajectory_absent"] is None and out["tracker_found"] == 1.0
    # 10 cm too far everywhere: the depth error says so, the image-plane error does not.
    off = video_path_figures(q, track, depth + 0.1, K, near, far, 128)
    assert off["traj_l1_px"] == 0.0
    assert off["traj_depth_err_m"] == pytest.approx(0.1, abs=1e-6)
    assert off["traj3d_l1_m"] > 0.1 and off["traj3d_hsd_score"] < 1.0


def test_rgb_only_videos_have_no_3d_figures_and_never_found_ones_none_at_all():
    q = _case_path()
    rgb_only = video_path_figures(q, _track(q[:, :2], [True] * len(q)), None, K, 0.5, 2.0, 128)
    assert rgb_only["traj_l1_px"] == 0.0
    assert all(rgb_only[k] is None for k in VIDEO_TRAJECTORY_KEYS if "3d" in k or "depth" in k)
    lost = _track(np.repeat(q[:1, :2], len(q), axis=0), [True] + [False] * (len(q) - 1))
    absent = video_path_figures(q, lost, None, K, 0.5, 2.0, 128)
    assert all(absent[k] is None for k in VIDEO_TRAJECTORY_KEYS)
    assert "not found in any frame after the first" in absent["trajectory_absent"]
    assert absent["tracker_found"] == pytest.approx(1 / len(q))


def test_replay_figures_compare_the_replayed_centre_with_the_demonstration():
    q = _case_path()
    demo = np.stack([np.linspace(0.4, 0.6, len(q)), np.zeros(len(q)), np.full(len(q), 0.05)], axis=1)
    T = np.eye(4)
    T[:3, 3] = [0.0, -1.0, 1.0]
    same = replay_path_figures(q, q[:, :2], demo, demo, T)
    assert same["replay_traj_l1_px"] == 0.0 and same["replay_traj3d_l1_m"] == 0.0
    assert same["replay_traj3d_hsd_score"] == 1.0
    stayed = replay_path_figures(q, np.repeat(q[:1, :2], len(q), 0), demo, np.repeat(demo[:1], len(q), 0), T)
    assert stayed["replay_traj_hsd_px"] == pytest.approx(50.0)
    assert stayed["replay_traj3d_hsd_m"] == pytest.approx(0.2)
    assert stayed["replay_traj3d_hsd_score"] == pytest.approx(0.0)


def test_wrong_object_moved_when_the_object_stays_and_a_copy_leaves_its_place():
    n = 6
    still = np.full((n, 2), 30.0)
    moved = np.stack([np.linspace(30, 80, n), np.full(n, 30.0)], axis=1)
    everywhere = np.ones(n, bool)
    assert wrong_object_moved(_track(moved, everywhere, [still], [everywhere])) is False
    assert wrong_object_moved(_track(still, everywhere, [moved], [everywhere])) is True
    assert wrong_object_moved(_track(moved, everywhere)) is None  # no copies: nothing to say
    # A copy's track that joined the carried object ends where the object does: not a moved copy.
    short = np.stack([np.linspace(30, 40, n), np.full(n, 30.0)], axis=1)
    joined = np.stack([np.linspace(60, 40, n), np.full(n, 30.0)], axis=1)
    assert wrong_object_moved(_track(short, everywhere, [joined], [everywhere])) is False
    # The tracks swapped where the carried object crossed a copy in the image (the object's track
    # ends on the copy's place, the copy's on the target): the object left its place, so it moved.
    to_copy = np.stack([np.linspace(30, 45, n), np.full(n, 30.0)], axis=1)
    copy_to_target = np.stack([np.linspace(45, 90, n), np.full(n, 30.0)], axis=1)
    assert wrong_object_moved(_track(to_copy, everywhere, [copy_to_target], [everywhere])) is False
    # The object stayed; the moved copy's track was lost where it was lifted, but its place is empty.
    lost = np.zeros(n, bool)
    lost[0] = True
    held = np.ones((2, n))
    held[1, 2:] = 0.0
    assert wrong_object_moved(_track(still, everywhere, [still + 15], [lost], held=held)) is True
    # A copy whose track drifts a little and whose place holds has not moved.
    drift = still + 15 + np.linspace(0, 5, n)[:, None]
    assert wrong_object_moved(_track(still, everywhere, [drift], [everywhere], held=np.ones((2, n)))) is False


def test_hidden_frames_are_the_demonstrations_and_the_object_must_come_back_after_them():
    """A demonstration hides the object where it shows under half of frame 0's pixels; the
    figures read the video's tracker over those frames and over the frames after them where the
    demonstration shows it again."""
    mask = np.zeros((8, 10, 10), bool)
    mask[:, 2:6, 2:6] = True  # 16 pixels
    mask[3:5, 2:6, 2:5] = False  # frames 3, 4: 4 pixels, hidden
    mask[5, 2:6, 2:4] = False  # frame 5: 8 pixels, exactly half: not hidden
    assert demo_hidden(mask).tolist() == [False, False, False, True, True, False, False, False]
    found = np.array([True, True, True, False, True, True, False, True])
    assert found_while_hidden(found, mask) == 0.5
    assert found_after_hidden(found, mask) == 2 / 3  # frames 5, 6, 7
    assert found_after_hidden(found[:6], mask) == 1.0  # a shorter video: its frames only (5)
    always = np.ones((8, 10, 10), bool)
    assert found_while_hidden(found, always) is None and found_after_hidden(found, always) is None
    ends_hidden = mask.copy()
    ends_hidden[3:, 2:6, 2:5] = False
    assert found_after_hidden(found, ends_hidden) is None  # never shown again


def test_every_figure_is_named_once_and_headed_both_ways():
    keys = [f.key for f in FIGURES]
    assert len(keys) == len(set(keys))
    assert figure("traj_l1_px").heading() == "Object traj. L1 [px] ↓"
    assert figure("depth_psnr_db").heading(latex=True) == r"Depth PSNR$\uparrow$"
    assert [f.key for f in paper_columns()][:5] == [
        "motion_smoothness_linear",
        "background_consistency_clip",
        "subject_consistency_dinov2",
        "flicker",
        "traj_l1_px",
    ]
    assert {"traj_l1_px", "tracker_found", "traj3d_l1_m", "wrong_object_moved_video"} <= set(mean_fields())
    with pytest.raises(InvalidArgumentError, match="no figure"):
        figure("nope")


def test_a_registered_figure_joins_every_output_and_cannot_shadow_another():
    extra = Figure("x_px", "X [px]", "X", ".1f", "lower", "trajectory", "x", compute=lambda inputs: 1.0)
    register_figure(extra)
    try:
        assert figures()[-1] is extra and "x_px" in mean_fields()
        from d2a_bench.suites import checkable_figures

        assert "x_px" in checkable_figures()
        with pytest.raises(InvalidArgumentError, match="exists already"):
            register_figure(extra)
    finally:
        unregister_figure("x_px")
    assert "x_px" not in mean_fields()
    with pytest.raises(InvalidArgumentError, match="needs its compute"):
        register_figure(Figure("y", "Y", "Y", ".1f", None, "video", "y"))
    with pytest.raises(InvalidArgumentError, match="exists already"):
        register_figure(Figure("traj_l1_px", "Y", "Y", ".1f", None, "video", "y", compute=lambda i: 0.0))


def test_a_video_that_loses_the_object_gets_no_trajectory_figures_but_a_reason(small_dataset):
    """The evaluator's figures of a video whose frames after the first show no object: absent
    (None) with the reason, never the first frame's zero error; the other figures stay."""
    from d2a_bench.conditioning.case import case_from_episode
    from d2a_bench.dataset.reader import iter_episodes
    from d2a_bench.evaluation.case_eval import video_metrics
    from d2a_bench.video import Video

    episode = next(iter_episodes(small_dataset))
    case = case_from_episode(episode, "case_0000")[0]
    rgb = np.zeros_like(episode.rgb)
    rgb[0] = episode.rgb[0]
    out = video_metrics(case, Video(rgb, episode.depth_m), episode)
    assert out["trajectory_absent"].startswith("the object was not found in any frame after the first")
    assert all(out[k] is None for k in VIDEO_TRAJECTORY_KEYS)
    assert out["tracker_found"] == pytest.approx(1 / len(rgb)) and out["flicker"] is not None
    honest = video_metrics(case, Video(episode.rgb, episode.depth_m), episode)
    assert honest["trajectory_absent"] is None and honest["traj_l1_px"] < 2.0 and honest["traj3d_l1_m"] < 0.03

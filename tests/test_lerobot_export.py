"""export-dataset --format lerobot: LeRobot's v3.0 files, read back by our reader and by
LeRobot's own ``LeRobotDataset`` (the ``lerobot-dataset`` package, when installed)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pyarrow")

from d2a_bench.cli import main
from d2a_bench.dataset.lerobot_check import check_lerobot_export, read_lerobot_episode
from d2a_bench.dataset.lerobot_features import DEPTH_KEY, MASK_KEY, RGB_KEY, DepthEncoding, png
from d2a_bench.dataset.lerobot_stats import feature_stats, pool_stats, sample_indices
from d2a_bench.dataset.reader import episode_folders, read_episode

REPO = "d2a/pickplace-test"


@pytest.fixture(scope="module")
def exported(small_dataset, tmp_path_factory):
    root = tmp_path_factory.mktemp("lerobot")
    argv = [
        "export-dataset",
        str(small_dataset),
        "--format",
        "lerobot",
        "--repo-id",
        REPO,
        "--out",
        str(root),
    ]
    assert main(argv) == 0
    return root / REPO


def test_the_layout_is_lerobots_v3(exported, small_dataset):
    info = json.loads((exported / "meta/info.json").read_text())
    n = sum(read_episode(f).rgb.shape[0] for f in episode_folders(small_dataset))
    assert info["codebase_version"] == "v3.0" and info["fps"] == 8 and info["total_episodes"] == 3
    assert info["total_frames"] == n and info["splits"] == {"train": "0:3"}
    assert info["features"][RGB_KEY]["dtype"] == "video" and info["features"][DEPTH_KEY]["dtype"] == "image"
    assert info["features"][DEPTH_KEY]["shape"] == [128, 128, 3]
    assert info["features"][MASK_KEY]["dtype"] == "string"  # an image feature would be a camera to policies
    for path in (
        "meta/stats.json",
        "meta/tasks.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
        "data/chunk-000/file-000.parquet",
        f"videos/{RGB_KEY}/chunk-000/file-000.mp4",
    ):
        assert (exported / path).is_file(), path
    stats = json.loads((exported / "meta/stats.json").read_text())
    assert stats["observation.state"]["count"] == [n] and np.shape(stats[RGB_KEY]["mean"]) == (3, 1, 1)
    for key in (RGB_KEY, DEPTH_KEY):  # visual statistics describe LeRobot's [0, 1] floats
        assert np.min(stats[key]["min"]) >= 0.0 and np.max(stats[key]["max"]) <= 1.0, key
    assert np.shape(stats[DEPTH_KEY]["mean"]) == (3, 1, 1)


def test_info_json_is_portable_and_describes_depth_and_camera(exported, small_dataset):
    """No path of the machine that wrote it; depth's encoding and the camera are stated."""
    text = (exported / "meta/info.json").read_text()
    info = json.loads(text)
    assert str(small_dataset.resolve()) not in text and str(exported.resolve()) not in text
    assert info["d2a_bench"]["source_dataset"] == small_dataset.name
    depth = info["features"][DEPTH_KEY]["info"]
    assert (depth["near_m"], depth["far_m"]) == (0.85, 2.0) and "no_return" in depth
    camera = info["d2a_bench"]["camera"]
    assert np.shape(camera["intrinsics"]) == (3, 3) and np.shape(camera["T_world_cam"]) == (4, 4)


def test_every_frame_reads_back_as_recorded(exported, small_dataset):
    """State, action and depth bit for bit; RGB the dataset's own decoded frames; success per frame."""
    for index, folder in enumerate(episode_folders(small_dataset)):
        ep, got = read_episode(folder), read_lerobot_episode(exported, index)
        assert got["meta"]["d2a/seed"] == ep.seed and got["meta"]["tasks"] == [ep.prompt]
        np.testing.assert_array_equal(got["observation.state"][:, :7], ep.joints)
        np.testing.assert_array_equal(got["action"][:-1], ep.actions)
        np.testing.assert_array_equal(got["action"][-1], ep.actions[-1])
        np.testing.assert_array_equal(got[RGB_KEY], ep.rgb)
        enc = DepthEncoding(0.85, 2.0)
        decoded = enc.near_m + got[DEPTH_KEY][..., 0] / 255.0 * (enc.far_m - enc.near_m)
        np.testing.assert_allclose(decoded, np.clip(ep.depth_m, 0.85, 2.0), atol=enc.step_m / 2 + 1e-6)
        assert (got[DEPTH_KEY][..., 0] == got[DEPTH_KEY][..., 2]).all()
        np.testing.assert_array_equal(got[MASK_KEY], ep.mask)
        np.testing.assert_array_equal(got["meta"]["d2a/camera/intrinsics"], ep.intrinsics)
        np.testing.assert_array_equal(got["object.pixel_xy"], ep.trajectory[:, :2])
        assert got["success"][-1] and not got["success"][0] and got["next.done"].sum() == 1


def test_the_check_finds_a_changed_action_and_depth(exported, small_dataset, tmp_path):
    """The check can fail: one action nudged and one depth pixel changed in a copy are both found."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    assert check_lerobot_export(exported, small_dataset, progress=False).ok
    copy = tmp_path / "tampered"
    shutil.copytree(exported, copy)
    path = copy / "data/chunk-000/file-000.parquet"
    table = pq.read_table(path)
    rows = table.to_pylist()
    rows[3]["action"][0] += 1e-6
    depth = np.asarray(read_lerobot_episode(exported, 0)[DEPTH_KEY][0]).copy()
    depth[5, 5, 1] ^= 1  # the lowest bit of one channel of one pixel flipped
    rows[0][DEPTH_KEY] = {"bytes": png(depth), "path": None}
    pq.write_table(pa.Table.from_pylist(rows, schema=table.schema), path)
    check = check_lerobot_export(copy, small_dataset, progress=False)
    assert check.state_action_mismatches == 1 and check.depth_mismatched_pixels == 1 and not check.ok


def test_statistics_pool_like_one_pass_over_all_frames():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(30, 4)), rng.normal(2.0, 3.0, size=(50, 4))
    pooled, whole = pool_stats([feature_stats(a), feature_stats(b)]), feature_stats(np.concatenate([a, b]))
    for key in ("min", "max", "mean", "std", "count"):
        np.testing.assert_allclose(pooled[key], whole[key], err_msg=key)
    frames = rng.integers(0, 256, size=(7, 3, 4, 5)).astype(np.uint8)
    visual = feature_stats(frames, visual=True, scale=255.0)
    assert visual["mean"].shape == (3, 1, 1)
    np.testing.assert_allclose(visual["mean"][:, 0, 0], frames.mean(axis=(0, 2, 3)) / 255.0)
    assert sample_indices(49) == list(range(49)) and len(sample_indices(1000)) == 177


@pytest.mark.parametrize("repo_id", ["../x", "bad id!", "d2a/", "/x", "a/b/c", "-x", "a..b"])
def test_a_bad_repo_id_is_refused(small_dataset, tmp_path, capsys, repo_id):
    """Only NAME or OWNER/NAME as the Hub spells them is written."""
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--out", str(tmp_path)]
    assert main([*argv, f"--repo-id={repo_id}"]) == 2
    assert "expected NAME or OWNER/NAME" in capsys.readouterr().err and not any(tmp_path.iterdir())


def test_an_export_refuses_to_overwrite_without_the_flag(exported, small_dataset, capsys):
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--out", str(exported.parent.parent)]
    assert main([*argv, "--repo-id", REPO]) == 2 and "pass --overwrite" in capsys.readouterr().err
    assert main(argv) == 2 and "needs --repo-id" in capsys.readouterr().err


def test_overwrite_never_deletes_what_is_not_an_export(small_dataset, tmp_path, capsys):
    """A folder of the user's at OUT/REPO_ID is refused, flag or not, and left as it was."""
    mine = tmp_path / "d2a" / "pp" / "mine.txt"
    mine.parent.mkdir(parents=True)
    mine.write_text("keep")
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--repo-id", "d2a/pp"]
    assert main([*argv, "--out", str(tmp_path), "--overwrite"]) == 2
    err = capsys.readouterr().err
    assert "is not a LeRobot export (mine.txt)" in err and "--overwrite" not in err
    assert mine.read_text() == "keep" and sorted(p.name for p in mine.parent.iterdir()) == ["mine.txt"]


def test_an_out_that_is_a_file_is_refused(small_dataset, tmp_path, capsys):
    """--out naming a file: one line, exit 2, the file untouched."""
    out = tmp_path / "afile"
    out.write_text("keep")
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--repo-id", "d2a/pp"]
    assert main([*argv, "--out", str(out)]) == 2
    assert "is a file" in capsys.readouterr().err and out.read_text() == "keep"


def test_overwrite_replaces_an_export(exported, small_dataset, tmp_path):
    """--overwrite on an export writes a complete new one in its place."""
    import shutil

    copy = tmp_path / "d2a" / "again"
    shutil.copytree(exported, copy)
    (copy / "meta" / "stats.json").write_text("{}")
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--repo-id", "d2a/again"]
    assert main([*argv, "--out", str(tmp_path), "--overwrite"]) == 0
    assert (
        json.loads((copy / "meta" / "stats.json").read_text())
        and check_lerobot_export(copy, small_dataset, progress=False).ok
    )


def test_an_independent_validator_passes_the_layout(exported):
    """lerobot-doctor (a third-party checker of LeRobot v2/v3 datasets) finds no failure, and
    its format, timing, video and feature checks pass outright."""
    pytest.importorskip("lerobot_doctor")
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-m", "lerobot_doctor.cli", "check", str(exported), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    report = json.loads(run.stdout)
    severity = {c["name"]: c["severity"] for c in report["checks"]}
    assert report["summary"]["FAIL"] == 0, severity
    for name in (
        "Metadata & Format Compliance",
        "Temporal Consistency",
        "Video Integrity",
        "Feature Consistency",
    ):
        assert severity[name] == "PASS", (name, report)


def test_lerobots_own_loader_reads_the_export(exported, small_dataset, tmp_path):
    """LeRobot's LeRobotDataset, in the environment ``$D2A_LEROBOT_PYTHON`` names (LeRobot pins an
    older torch; README, "LeRobot"), loads every frame through a DataLoader, and the values are ours."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    side = os.environ.get("D2A_LEROBOT_PYTHON")
    if not side:
        pytest.skip("set D2A_LEROBOT_PYTHON to a Python with lerobot==0.4.4 to run LeRobot's own loader")
    bench = Path(__file__).parents[1] / "benchmarks"
    sys.path.insert(0, str(bench))
    try:
        from bench_lerobot_export import write_expected
    finally:
        sys.path.remove(str(bench))
    write_expected(small_dataset, tmp_path / "expected.npz")
    argv = [side, str(bench / "lerobot_side_check.py"), "--root", str(exported), "--repo-id", REPO]
    run = subprocess.run(
        [*argv, "--expected", str(tmp_path / "expected.npz")], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(run.stdout)
    assert (
        report["episodes"] == 3 and report["frames"] == report["frames_expected"] and report["index_in_order"]
    )
    for key in (
        "state_frames_differing",
        "action_frames_differing",
        "depth_pixels_differing",
        "mask_pixels_differing",
        "tasks_differing",
    ):
        assert report[key] == 0, (key, report)
    assert report["rgb_max_abs_vs_dataset"] == 0, report
    assert report["depth_dtype_as_loaded"] == "float32" and report["depth_shape_as_loaded"] == [3, 128, 128]
    assert max(report["stats_error_vs_loaded"].values()) < 1e-5, report  # the statistics are of what loads


def _side_bin() -> Path:
    """The bin folder of the environment ``$D2A_LEROBOT_PYTHON`` names (skips the test without one)."""
    import os

    side = os.environ.get("D2A_LEROBOT_PYTHON")
    if not side:
        pytest.skip("set D2A_LEROBOT_PYTHON to a Python with lerobot==0.4.4 to run LeRobot's own tools")
    return Path(side).parent


def test_lerobots_viewer_writes_its_recording(exported, tmp_path):
    """lerobot-dataset-viz reads every feature, depth included, and saves its .rrd file."""
    import subprocess

    side = _side_bin()
    probe = subprocess.run([str(side / "python"), "-c", "import torchcodec.decoders"], capture_output=True)
    if probe.returncode != 0:  # the viewer has no video-backend flag: it decodes with torchcodec
        pytest.skip("lerobot-dataset-viz needs torchcodec's FFmpeg shared libraries (docs/datasets.md)")
    argv = [str(side / "lerobot-dataset-viz"), "--repo-id", REPO, "--root", str(exported)]
    run = subprocess.run(
        [*argv, "--episode-index", "0", "--save", "1", "--output-dir", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert [f.stat().st_size > 10_000 for f in tmp_path.glob("*.rrd")] == [True]


def test_lerobot_trains_act_on_the_export(exported, tmp_path):
    """lerobot-train --policy.type=act runs CPU steps on RGB and depth with a finite, falling loss."""
    import re
    import subprocess

    argv = [
        str(_side_bin() / "lerobot-train"),
        f"--dataset.repo_id={REPO}",
        f"--dataset.root={exported}",
        "--dataset.video_backend=pyav",  # no FFmpeg shared libraries needed
        "--policy.type=act",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        "--policy.pretrained_backbone_weights=null",  # offline: no torchvision download
        "--steps=4",
        "--batch_size=4",
        "--num_workers=0",
        "--log_freq=1",
        "--save_freq=4",
        "--wandb.enable=false",
        "--eval_freq=0",
        f"--output_dir={tmp_path / 'act'}",
    ]
    run = subprocess.run(argv, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    losses = [float(x) for x in re.findall(r"\bloss:([0-9.eE+-]+)", run.stdout + run.stderr)]
    assert len(losses) == 4 and np.isfinite(losses).all() and losses[-1] < losses[0], losses
    saved = json.loads(next((tmp_path / "act").rglob("pretrained_model/config.json")).read_text())
    cameras = {k: v["shape"] for k, v in saved["input_features"].items() if v["type"] == "VISUAL"}
    assert cameras == {RGB_KEY: [3, 128, 128], DEPTH_KEY: [3, 128, 128]}  # depth is one of ACT's cameras


def test_the_printed_load_line_loads_the_export(small_dataset, tmp_path, capsys):
    """The line export-dataset prints, run as printed in LeRobot's environment, loads a frame;
    it names PyAV, so it needs no FFmpeg shared libraries."""
    import subprocess

    side = _side_bin()
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--repo-id", "d2a/line"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1].removeprefix("load it with LeRobot: ")
    assert "video_backend='pyav'" in line and str(tmp_path) in line
    code = f"from lerobot.datasets.lerobot_dataset import LeRobotDataset\nds = {line}\nprint(ds[0]['index'])"
    run = subprocess.run([str(side / "python"), "-c", code], capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "tensor(0)", run.stderr[-2000:]

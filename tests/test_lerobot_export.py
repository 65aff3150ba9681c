"""export-dataset --format lerobot: LeRobot's v3.0 files, read back by our reader and by
LeRobot's own ``LeRobotDataset`` (the ``lerobot-dataset`` package, when installed)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("pyarrow")

from d2a_bench.cli import main
from d2a_bench.dataset.lerobot_export import (
    DEPTH_KEY,
    RGB_KEY,
    check_lerobot_export,
    feature_stats,
    pool_stats,
    read_lerobot_episode,
    sample_indices,
)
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
    assert np.min(stats[RGB_KEY]["min"]) >= 0.0 and np.max(stats[RGB_KEY]["max"]) <= 1.0


def test_every_frame_reads_back_as_recorded(exported, small_dataset):
    """State, action and depth bit for bit; RGB the dataset's own decoded frames; success per frame."""
    for index, folder in enumerate(episode_folders(small_dataset)):
        ep, got = read_episode(folder), read_lerobot_episode(exported, index)
        assert got["meta"]["d2a/seed"] == ep.seed and got["meta"]["tasks"] == [ep.prompt]
        np.testing.assert_array_equal(got["observation.state"][:, :7], ep.joints)
        np.testing.assert_array_equal(got["action"][:-1], ep.actions)
        np.testing.assert_array_equal(got["action"][-1], ep.actions[-1])
        np.testing.assert_array_equal(got[RGB_KEY], ep.rgb)
        np.testing.assert_allclose(got[DEPTH_KEY] / 1000.0, ep.depth_m, atol=1e-6)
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
    png = np.asarray(read_lerobot_episode(exported, 0)[DEPTH_KEY][0]).copy()
    png[5, 5] ^= 1  # the lowest bit flipped (65535, no return, stays 16-bit)
    from d2a_bench.dataset.lerobot_export import _png16

    rows[0][DEPTH_KEY] = {"bytes": _png16(png), "path": None}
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


def test_an_export_refuses_to_overwrite_and_a_bad_repo_id(exported, small_dataset, capsys):
    argv = ["export-dataset", str(small_dataset), "--format", "lerobot", "--out", str(exported.parent.parent)]
    assert main([*argv, "--repo-id", REPO]) == 2 and "exists already" in capsys.readouterr().err
    assert (
        main([*argv, "--repo-id", "../x"]) == 2 and "expected NAME or OWNER/NAME" in capsys.readouterr().err
    )
    assert main(argv) == 2 and "needs --repo-id" in capsys.readouterr().err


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
        "tasks_differing",
    ):
        assert report[key] == 0, (key, report)
    assert report["rgb_max_abs_vs_dataset"] == 0, report

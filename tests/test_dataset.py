"""Datasets: layout, integrity, resuming, and refusing to clobber."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import baseline_parsers
import numpy as np
import pytest
from conftest import DEFAULT_ENV

from d2a_bench.dataset import layout as L
from d2a_bench.dataset.generate import generate_dataset
from d2a_bench.dataset.reader import episode_folders, iter_episodes, read_episode, read_manifest
from d2a_bench.dataset.validate import validate_dataset
from d2a_bench.errors import DatasetError, InvalidArgumentError


def _copy(src: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "copy"
    shutil.copytree(src, dst)
    return dst


def test_layout_and_index_files(small_dataset):
    """A dataset has the manifest, card, CogVideoX-style metadata and per-episode files."""
    manifest = read_manifest(small_dataset)
    assert manifest["n_episodes"] == 3 and manifest["base_seed"] == 100
    assert [e["seed"] for e in manifest["episodes"]] == [100, 101, 102]
    assert manifest["versions"]["mujoco"].startswith("4.0")
    meta = json.loads((small_dataset / L.METADATA_FILE).read_text())
    assert len(meta) == manifest["n_success"]
    assert all(set(m) == {"file_path", "text", "type", "width", "height"} for m in meta)
    assert all(m["type"] == "video" and (m["width"], m["height"]) == (128, 128) for m in meta)
    assert all((small_dataset / m["file_path"]).is_file() for m in meta)
    card = (small_dataset / L.CARD_FILE).read_text()
    assert "D2A-PickPlace-v0" in card and "mujoco" in card


def test_videox_fun_reads_every_frame_with_the_documented_flags(small_dataset):
    """VideoX-Fun's dataset (data_root joined to file_path) with --video_sample_stride=1
    --video_sample_n_frames=49 takes all 49 frames; its README's stride 3 takes 16; the bucket
    sampler finds width and height in the entry, without opening the video."""
    meta = small_dataset / L.METADATA_FILE
    samples = baseline_parsers.videox_fun_samples(meta, small_dataset, stride=1, n_frames=49)
    assert samples and all(s["path"].is_file() for s in samples)
    assert all(s["indices"] == list(range(49)) and s["size"] == (128, 128) for s in samples)
    assert all(s["text"].startswith("The robotic arm") for s in samples)
    strided = baseline_parsers.videox_fun_samples(meta, small_dataset, stride=3, n_frames=49)
    assert all(len(s["indices"]) == 16 for s in strided)


def test_episodes_read_back_with_the_design_shapes(small_dataset):
    """Every episode has N frames of video, depth and masks, N joint rows and N-1 actions."""
    for ep in iter_episodes(small_dataset):
        n = ep.n_frames
        assert n == 49 and ep.rgb.shape == (n, 128, 128, 3)
        assert ep.depth_m.shape == ep.mask.shape == (n, 128, 128)
        assert ep.joints.shape == (n, 7) and ep.gripper.shape == (n,)
        assert ep.actions.shape == (n - 1, 8) and len(ep.phases) == n - 1
        assert ep.trajectory.shape == (n, 3) and ep.object_pose.shape == (n, 7)
        assert ep.gripper[0] == 0.0 and ep.gripper.max() == 1.0
        # Frame i's gripper state is the command of action i-1.
        np.testing.assert_array_equal(ep.gripper[1:], ep.actions[:, 7])


def test_depth_is_lossless_to_a_millimetre(make, small_dataset):
    """Stored depth equals a fresh render of the same seed to within 0.5 mm."""
    env = make()
    obs, _ = env.reset(seed=100)
    ep = read_episode(episode_folders(small_dataset, include_failed=True)[0])
    near = obs["depth"] < 60
    assert np.abs(ep.depth_m[0][near] - obs["depth"][near]).max() <= 0.0005 + 1e-6


def test_validate_passes_a_fresh_dataset(small_dataset):
    """validate finds nothing wrong with what generate wrote."""
    report = validate_dataset(small_dataset, progress=False)
    assert report.ok, report.problems
    assert report.n_checked == 3


@pytest.mark.parametrize("victim", ["rgb.mp4", "depth_mm.npz", "mask.npz", "episode.json"])
def test_validate_names_a_corrupted_file(small_dataset, tmp_path, victim):
    """Flipping bytes in one file makes validate report that file."""
    root = _copy(small_dataset, tmp_path)
    path = root / read_manifest(root)["episodes"][1]["path"] / victim
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    report = validate_dataset(root, progress=False)
    assert not report.ok
    assert any(str(path) in p for p in report.problems)


def test_validate_reports_missing_and_unlisted_episodes(small_dataset, tmp_path):
    """A deleted file and a stray episode folder are both reported."""
    root = _copy(small_dataset, tmp_path)
    (root / "episode_000000" / "mask.npz").unlink()
    (root / "episode_000099").mkdir()
    problems = "\n".join(validate_dataset(root, progress=False).problems)
    assert "mask.npz: missing" in problems and "episode_000099: not listed" in problems


def test_rerun_resumes_and_regenerates_only_what_is_missing(small_dataset, tmp_path):
    """After a kill (a half-written temp folder, one episode lost), a re-run fills the hole identically."""
    root = _copy(small_dataset, tmp_path)
    manifest = read_manifest(root)
    lost = root / manifest["episodes"][1]["path"]
    kept = root / manifest["episodes"][0]["path"]
    stamp = (kept / "rgb.mp4").stat().st_mtime_ns
    shutil.rmtree(lost)
    (root / L.MANIFEST_FILE).unlink()
    (root / ".episode_000001.tmp-12345").mkdir()  # what a killed worker leaves
    again = generate_dataset(DEFAULT_ENV, 3, 100, root, workers=1, progress=False)
    assert again["episodes"] == manifest["episodes"]  # same files, same hashes
    assert (kept / "rgb.mp4").stat().st_mtime_ns == stamp
    assert not list(root.glob(".*.tmp-*"))
    assert validate_dataset(root, progress=False).ok


def test_rerun_with_more_episodes_extends(small_dataset, tmp_path):
    """Asking for more episodes in the same folder adds the next seeds."""
    root = _copy(small_dataset, tmp_path)
    manifest = generate_dataset(DEFAULT_ENV, 4, 100, root, workers=1, progress=False)
    assert [e["seed"] for e in manifest["episodes"]] == [100, 101, 102, 103]


def test_parallel_workers_write_the_same_dataset(small_dataset, tmp_path):
    """Two spawned workers produce the same episodes as one process."""
    manifest = generate_dataset(DEFAULT_ENV, 3, 100, tmp_path / "par", workers=2, progress=False)
    assert manifest["episodes"] == read_manifest(small_dataset)["episodes"]


def test_refuses_a_foreign_folder(tmp_path):
    """A non-empty folder that is not a d2a-bench dataset is left alone."""
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(DatasetError, match="not a d2a-bench dataset"):
        generate_dataset(DEFAULT_ENV, 1, 0, tmp_path, progress=False)
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_refuses_a_dataset_of_another_seed(small_dataset, tmp_path):
    """Generating seed 0 into a seed-100 dataset is refused."""
    root = _copy(small_dataset, tmp_path)
    with pytest.raises(DatasetError, match="base_seed"):
        generate_dataset(DEFAULT_ENV, 3, 0, root, progress=False)


def test_unwritable_output_is_a_clear_error(tmp_path):
    """An --out that cannot be created says so."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(DatasetError, match=r"cannot write|not a folder"):
        generate_dataset(DEFAULT_ENV, 1, 0, blocker / "sub", progress=False)
    with pytest.raises(DatasetError, match="not a folder"):
        generate_dataset(DEFAULT_ENV, 1, 0, blocker, progress=False)


@pytest.mark.parametrize(
    ("episodes", "seed", "workers"), [(0, 0, 1), (-3, 0, 1), (2, -1, 1), (2, 0, 0), (1.5, 0, 1)]
)
def test_bad_counts_are_rejected(tmp_path, episodes, seed, workers):
    """Non-positive or non-integer counts and negative seeds are refused before any work."""
    with pytest.raises(InvalidArgumentError):
        generate_dataset(DEFAULT_ENV, episodes, seed, tmp_path / "x", workers=workers, progress=False)
    assert not (tmp_path / "x").exists()


def test_unfinished_dataset_says_how_to_resume(small_dataset, tmp_path):
    """Reading a dataset without a manifest explains that the run did not finish."""
    root = _copy(small_dataset, tmp_path)
    (root / L.MANIFEST_FILE).unlink()
    with pytest.raises(DatasetError, match="resume"):
        read_manifest(root)


def test_a_killed_run_resumes_cleanly(tmp_path):
    """SIGKILL in the middle of generate, then the same command: a complete, valid dataset."""
    import os
    import signal
    import subprocess
    import sys
    import time

    root = tmp_path / "ds"
    cmd = [
        sys.executable,
        "-m",
        "d2a_bench.cli",
        "generate",
        "--episodes",
        "5",
        "--seed",
        "40",
        "--out",
        str(root),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(root.glob("episode_*")):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (root / L.MANIFEST_FILE).exists(), "the run finished before it was killed"
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    manifest = read_manifest(root)
    assert [e["seed"] for e in manifest["episodes"]] == [40, 41, 42, 43, 44]
    assert validate_dataset(root, progress=False).ok

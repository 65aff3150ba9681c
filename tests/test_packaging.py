"""The wheel carries assets/ and envs/, and an installed copy works without the source tree."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_wheel_installs_and_runs_outside_the_checkout(tmp_path: Path):
    """A non-editable install from the wheel finds its data and makes the env."""
    wheels = tmp_path / "wheels"
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(wheels),
            str(REPO),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("d2a_bench-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "d2a_bench/_data/envs/D2A-PickPlace-v0.yaml" in names
    assert "d2a_bench/_data/assets/scenes/pick_place_scene.xml" in names
    assert "d2a_bench/_data/assets/textures/table_wood.png" in names
    assert not any("franka" in n for n in names), "the Panda model must come from gymnasium-robotics"
    for shipped in (
        "policy/checkpoints/rgbd.pt",
        "policy/checkpoints/rgb.pt",
        "generator/checkpoints/full.pt",
    ):
        assert f"d2a_bench/{shipped}" in names, (
            f"{shipped} must ship: evaluate --method ours works out of the box"
        )

    target = tmp_path / "site"
    install = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr
    code = (
        "import d2a_bench, gymnasium; from d2a_bench.paths import envs_dir; "
        "print(d2a_bench.__file__); print(envs_dir()); "
        "env = gymnasium.make('D2A-PickPlace-v0'); obs, _ = env.reset(seed=0); print(obs['rgb'].shape)"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    run = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env=env,
    )
    assert run.returncode == 0, run.stderr
    module, envs, shape = run.stdout.split("\n")[:3]
    assert module.startswith(str(target)) and envs.startswith(str(target))
    assert shape == "(128, 128, 3)"


def test_the_repository_tracks_no_work_checkpoints_or_big_files():
    """checkpoints/work/ (resumable training state) stays out of git; no tracked file reaches 20 MB."""
    import shutil

    import pytest

    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    listed = subprocess.run(["git", "ls-files", "-z"], capture_output=True, cwd=REPO, check=True)
    tracked = [name for name in listed.stdout.decode().split("\0") if name]
    assert tracked and not [name for name in tracked if name.startswith("checkpoints/work/")]
    big = [n for n in tracked if (REPO / n).is_file() and (REPO / n).stat().st_size >= 20 * 2**20]
    assert big == []
    ignored = subprocess.run(
        ["git", "check-ignore", "data/x", "runs/x", "checkpoints/work/x"],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert ignored.stdout.split() == ["data/x", "runs/x", "checkpoints/work/x"]

"""Every envs/*.yaml file becomes a gymnasium id."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium
import pytest
import yaml

import d2a_bench
from d2a_bench.errors import ConfigError, UnknownEnvError
from d2a_bench.paths import envs_dir
from d2a_bench.registration import register_envs


@pytest.fixture(autouse=True)
def _own_envs_path(monkeypatch):
    """register_envs(folder) adds to D2A_ENVS_PATH; each test starts and ends without it."""
    monkeypatch.delenv("D2A_ENVS_PATH", raising=False)


def test_every_yaml_is_registered():
    """Importing d2a_bench registers one id per YAML file, with the episode's time limit."""
    ids = {p.stem for p in envs_dir().glob("*.yaml")}
    assert ids <= set(gymnasium.registry)
    assert {"D2A-PickPlace-v0", "D2A-PickPlace-320-v0", "D2A-PickPlace-Paper-v0"} <= ids
    for env_id in ids:
        frames = d2a_bench.get_env_config(env_id).episode.frames
        assert gymnasium.spec(env_id).max_episode_steps == frames - 1


def test_make_with_module_prefix_needs_no_import():
    """gymnasium.make("d2a_bench:ID") works in a fresh interpreter without importing d2a_bench."""
    code = (
        "import gymnasium; env = gymnasium.make('d2a_bench:D2A-PickPlace-v0'); "
        "obs, _ = env.reset(seed=1); print(obs['rgb'].shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "(128, 128, 3)" in out.stdout


def test_unknown_id_lists_known_ones():
    """An unknown id gets an error that lists the known ids."""
    with pytest.raises(UnknownEnvError, match="D2A-PickPlace-v0"):
        d2a_bench.make_env("D2A-Nope-v0")


def test_new_variant_is_one_yaml_file(tmp_path: Path):
    """Dropping a YAML file with a new id into a folder registers that id."""
    data = yaml.safe_load((envs_dir() / "D2A-PickPlace-v0.yaml").read_text())
    data["id"] = "D2A-PickPlace-Test96-v0"
    data["camera"]["width"] = data["camera"]["height"] = 96
    (tmp_path / "D2A-PickPlace-Test96-v0.yaml").write_text(yaml.safe_dump(data))
    assert register_envs(tmp_path) == ["D2A-PickPlace-Test96-v0"]
    env = gymnasium.make("D2A-PickPlace-Test96-v0")
    obs, _ = env.reset(seed=0)
    assert obs["rgb"].shape == (96, 96, 3)
    env.close()


def _variant(folder: Path, name: str, **changes) -> Path:
    data = yaml.safe_load((envs_dir() / "D2A-PickPlace-v0.yaml").read_text())
    data.update(changes)
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_broken_env_file_makes_only_its_env_unavailable(tmp_path: Path, caplog):
    """A misspelt key: one line naming file and key (with the right spelling), the other envs stay."""
    good = _variant(tmp_path, "good.yaml", id="D2A-PickPlace-Good-v0")
    bad = _variant(tmp_path, "bad.yaml", id="D2A-PickPlace-Bad-v0")
    bad.write_text(bad.read_text().replace("fovy_deg", "fov_deg"))
    assert register_envs(tmp_path) == ["D2A-PickPlace-Good-v0"]
    logged = [r.getMessage() for r in caplog.records]
    assert len(logged) == 1 and "\n" not in logged[0]
    assert str(bad) in logged[0] and "'camera.fov_deg'" in logged[0] and "fovy_deg" in logged[0]
    assert "D2A-PickPlace-Bad-v0" in d2a_bench.unavailable_envs()
    with pytest.raises(ConfigError, match=r"bad\.yaml: key 'camera\.fovy_deg' is missing"):
        d2a_bench.make_env("D2A-PickPlace-Bad-v0")
    with pytest.raises(ConfigError, match=r"bad\.yaml"):
        gymnasium.make("D2A-PickPlace-Bad-v0")
    assert d2a_bench.get_env_config("D2A-PickPlace-Good-v0").source == str(good)


def test_duplicate_id_and_unknown_task_are_unavailable(tmp_path: Path, caplog):
    """A second file with a known id, or a task nobody implements, is reported and skipped."""
    _variant(tmp_path, "a.yaml")
    _variant(tmp_path, "b.yaml", id="D2A-Stack-v0", task="stack")
    assert register_envs(tmp_path) == []
    assert "already defined" in caplog.text and "b.yaml: key 'task'" in caplog.text
    assert d2a_bench.make_env("D2A-PickPlace-v0") is not None  # the shipped one stays
    with pytest.raises(ConfigError, match="task"):
        d2a_bench.get_env_config("D2A-Stack-v0")


def test_commands_work_beside_a_broken_env_folder(tmp_path: Path):
    """With a broken file on D2A_ENVS_PATH, --help and envs run; envs names it; one stderr line."""
    import os

    (tmp_path / "D2A-Typo-v0.yaml").write_text("id: D2A-Typo-v0\nepisode: {frames: 49}\n")
    env = {**os.environ, "D2A_ENVS_PATH": str(tmp_path)}
    cli = [sys.executable, "-m", "d2a_bench"]
    helped = subprocess.run([*cli, "--help"], capture_output=True, text=True, timeout=120, env=env)
    assert helped.returncode == 0 and "usage" in helped.stdout
    listed = subprocess.run([*cli, "envs"], capture_output=True, text=True, timeout=120, env=env)
    assert listed.returncode == 0 and "D2A-PickPlace-v0: 128x128" in listed.stdout
    assert "D2A-Typo-v0: UNAVAILABLE" in listed.stdout
    assert listed.stderr.count("\n") == 1 and "D2A-Typo-v0.yaml" in listed.stderr
    assert "Traceback" not in helped.stderr + listed.stderr


def test_a_folder_on_the_envs_path_is_registered_in_workers(tmp_path: Path):
    """register_envs(folder) puts the folder on D2A_ENVS_PATH, so fresh processes register it too."""
    import os

    _variant(tmp_path, "mine.yaml", id="D2A-PickPlace-Mine-v0")
    register_envs(tmp_path)
    assert str(tmp_path.resolve()) in os.environ["D2A_ENVS_PATH"]
    code = "import d2a_bench; print(d2a_bench.get_env_config('D2A-PickPlace-Mine-v0').env_id)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "D2A-PickPlace-Mine-v0" in out.stdout, out.stderr

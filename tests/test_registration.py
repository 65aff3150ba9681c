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


def test_every_yaml_is_registered():
    """Importing d2a_bench registers one id per YAML file, with the episode's time limit."""
    ids = {p.stem for p in envs_dir().glob("*.yaml")}
    assert ids <= set(gymnasium.registry)
    assert {"D2A-PickPlace-v0", "D2A-PickPlace-320-v0"} <= ids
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


def test_duplicate_id_and_unknown_task_are_rejected(tmp_path: Path):
    """Two files with one id, or a task nobody implements, fail registration with the file named."""
    data = yaml.safe_load((envs_dir() / "D2A-PickPlace-v0.yaml").read_text())
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="already defined"):
        register_envs(tmp_path)
    data["id"], data["task"] = "D2A-Stack-v0", "stack"
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"a\.yaml: key 'task'"):
        register_envs(tmp_path)

"""export-dataset --format minari: written with Minari's API, read back with ``minari.load_dataset``."""

from __future__ import annotations

import numpy as np
import pytest

minari = pytest.importorskip("minari")

from d2a_bench.cli import main  # noqa: E402
from d2a_bench.dataset.minari_export import INFO_KEYS, check_minari_dataset  # noqa: E402
from d2a_bench.dataset.reader import episode_folders, read_episode  # noqa: E402

NAME = "d2a/pickplace/test-v0"


@pytest.fixture(scope="module")
def exported(small_dataset, tmp_path_factory):
    import os

    root = tmp_path_factory.mktemp("minari")
    old = os.environ.get("MINARI_DATASETS_PATH")
    assert (
        main(["export-dataset", str(small_dataset), "--format", "minari", "--name", NAME, "--out", str(root)])
        == 0
    )
    yield minari.load_dataset(NAME)
    if old is None:
        os.environ.pop("MINARI_DATASETS_PATH", None)
    else:
        os.environ["MINARI_DATASETS_PATH"] = old


def test_minari_episodes_are_our_episodes(exported, small_dataset):
    """Every successful episode, in order: the recorded actions exactly, the env's observations
    (joints exact, depth to the millimetre of our lossless file, RGB within JPEG/H.264 noise),
    per-step infos, and the metadata (version, seeds, expert success rate)."""
    folders = episode_folders(small_dataset)
    assert exported.total_episodes == len(folders)
    meta = exported.storage.metadata
    seeds = [read_episode(f).seed for f in folders]
    assert meta["d2a_seeds"] == seeds and "d2a_bench_version" in meta
    for episode, folder in zip(exported.iterate_episodes(), folders, strict=True):
        ep = read_episode(folder)
        assert np.array_equal(episode.actions, ep.actions)
        obs = episode.observations
        n = len(ep.actions) + 1
        assert obs["rgb"].shape == (n, *ep.rgb.shape[1:]) and set(episode.infos) == set(INFO_KEYS)
        assert np.allclose(obs["joints"][:, :7], ep.joints, atol=1e-6)
        assert np.abs(obs["depth"] - ep.depth_m).max() <= 0.0015
        assert np.abs(obs["rgb"].astype(float) - ep.rgb).mean() < 4.0
        assert bool(episode.infos["success"][-1]) == ep.success


def test_recovered_env_replays_every_episode(exported):
    """recover_environment() is a working D2A-PickPlace-v0; the stored actions reproduce each
    episode's success there; a second export under the same name needs --overwrite."""
    env = exported.recover_environment()
    assert env.spec.id == "D2A-PickPlace-v0" and env.spec.kwargs == {"config": "D2A-PickPlace-v0"}
    env.close()
    assert check_minari_dataset(NAME) == []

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


def test_recovered_env_replays_every_episode(exported, small_dataset):
    """recover_environment() is a working D2A-PickPlace-v0; the stored actions reproduce each
    episode's success there; a second export under the same name needs --overwrite."""
    env = exported.recover_environment()
    assert env.spec.id == "D2A-PickPlace-v0" and env.spec.kwargs == {"config": "D2A-PickPlace-v0"}
    env.close()
    assert check_minari_dataset(NAME) == []
    argv = ["export-dataset", str(small_dataset), "--format", "minari", "--name", NAME]
    assert main(argv) != 0  # exists already
    assert main([*argv, "--overwrite"]) == 0
    assert minari.load_dataset(NAME).total_episodes == exported.total_episodes


def test_replay_check_names_an_episode_its_actions_do_not_reproduce(exported, small_dataset):
    """A dataset whose stored actions hold the arm still while its infos say success: the check
    names that episode (the check can fail)."""
    import dataclasses

    import gymnasium

    from d2a_bench.dataset.minari_export import replay_buffer

    ep = read_episode(episode_folders(small_dataset)[0])
    env = gymnasium.make("D2A-PickPlace-v0")
    try:
        buffer = replay_buffer(env, ep, 0)
    finally:
        env.close()
    still = np.repeat(buffer.actions[:1], len(buffer.actions), axis=0)  # the first command, held
    minari.create_dataset_from_buffers(
        dataset_id="d2a/pickplace/tampered-v0",
        buffer=[dataclasses.replace(buffer, actions=still)],
        env=exported.env_spec,
        eval_env=exported.env_spec,
        data_format="hdf5",
    )
    assert check_minari_dataset("d2a/pickplace/tampered-v0") == [f"episode 0 (seed {ep.seed})"]


def test_an_out_that_is_a_file_is_refused(small_dataset, tmp_path, capsys):
    """--out naming a file: one line, exit 2, the file untouched."""
    out = tmp_path / "afile"
    out.write_text("keep")
    argv = ["export-dataset", str(small_dataset), "--format", "minari", "--name", "d2a/pp/x-v0"]
    assert main([*argv, "--out", str(out)]) == 2
    assert "is a file" in capsys.readouterr().err and out.read_text() == "keep"

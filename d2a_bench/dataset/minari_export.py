"""``export-dataset --format minari``: a d2a-bench dataset as a Minari dataset, written by Minari.

Minari (Farama's format for offline data) is written through its own API: the
dataset's env reset with each episode's seed and stepped with its recorded
actions into Minari ``EpisodeBuffer`` s, then ``minari.create_dataset_from_buffers``
(its ``DataCollector`` would do the same, but needs jax to append steps). So the
observations are the env's own (rgb, depth, joints: Minari JPEG-encodes the
RGB frames, as our MP4 is lossy; depth and joints are exact), the actions
are the recorded ones, and the per-step ``info`` holds what Minari can store
(success, the object's pose and pixel position, its relative depth, grasp and
lift, the end effector). The env spec goes with it, so
``minari.load_dataset(name).recover_environment()`` makes a working env.

Every exported episode is replayed twice: while it is exported (its success
must equal the recorded one, else the export stops: the simulator disagrees
with the dataset) and afterwards in the recovered env from the stored actions
(:func:`check_minari_dataset`).
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from d2a_bench.dataset.reader import episode_folders, read_episode, read_manifest
from d2a_bench.errors import DatasetError, MissingExtraError

INFO_KEYS = (
    "success",
    "object_pos_m",
    "object_quat_wxyz",
    "object_px",
    "object_rel_depth",
    "is_grasped",
    "max_lift_m",
    "ee_pos_m",
)
"""The env's per-step info kept in the Minari dataset (plain arrays and scalars)."""


def _minari() -> Any:
    try:
        import minari
    except ImportError as exc:
        raise MissingExtraError(
            "export-dataset --format minari needs Minari: pip install 'd2a-bench[minari]'"
        ) from exc
    return minari


def _info(info: dict[str, Any]) -> dict[str, Any]:
    """The info keys Minari stores, as arrays of fixed dtype."""
    return {
        k: np.asarray(info[k], dtype=bool if k in ("success", "is_grasped") else np.float64)
        for k in INFO_KEYS
    }


def _stack(items: list[dict[str, Any]]) -> dict[str, Any]:
    return {k: np.stack([np.asarray(item[k]) for item in items]) for k in items[0]}


def replay_buffer(env: Any, episode: Any, index: int) -> Any:
    """One recorded episode replayed in ``env`` into a Minari ``EpisodeBuffer`` (the env's
    observations and infos, the recorded actions, N frames and N-1 steps)."""
    from minari.data_collector import EpisodeBuffer

    obs, info = env.reset(seed=episode.seed)
    observations, infos = [obs], [_info(info)]
    rewards, terminations, truncations = [], [], []
    for action in episode.actions:
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        infos.append(_info(info))
        rewards.append(float(reward))
        terminations.append(bool(terminated))
        truncations.append(bool(truncated))
    return EpisodeBuffer(
        id=index,
        seed=int(episode.seed),
        observations=_stack(observations),
        actions=np.asarray(episode.actions, dtype=np.float32),
        rewards=rewards,
        terminations=terminations,
        truncations=truncations,
        infos=_stack(infos),
    )


@dataclass(frozen=True)
class MinariExport:
    name: str
    path: Path
    episodes: int
    seconds: float
    size_bytes: int


def export_minari(
    root: Path, name: str, out: Path | None = None, progress: bool = True, overwrite: bool = False
) -> MinariExport:
    """Writes the successful episodes of the dataset ``root`` as the Minari dataset ``name``
    (under ``out``, else ``$MINARI_DATASETS_PATH`` or Minari's default ``~/.minari/datasets``)."""
    minari = _minari()
    import gymnasium

    import d2a_bench  # noqa: F401  (registers the env ids)
    from d2a_bench.versions import versions

    manifest = read_manifest(Path(root))
    folders = episode_folders(Path(root))
    if not folders:
        raise DatasetError(f"{root} holds no successful episodes to export")
    if out is not None:
        if Path(out).exists() and not Path(out).is_dir():
            raise DatasetError(f"--out {out} is a file; it names Minari's datasets folder")
        os.environ["MINARI_DATASETS_PATH"] = str(Path(out).resolve())
    if name in minari.list_local_datasets():
        if not overwrite:
            raise DatasetError(
                f"a Minari dataset {name!r} exists already; pass --overwrite or another --name"
            )
        minari.delete_dataset(name)
    env_id = manifest["env_id"]
    env = gymnasium.make(env_id)
    assert env.spec is not None
    spec = dataclasses.replace(env.spec, kwargs={"config": env_id})
    version = versions()["d2a-bench"]
    start = time.monotonic()
    buffers, seeds = [], []
    try:
        for index, folder in enumerate(tqdm(folders, desc="minari", disable=not progress, unit="ep")):
            ep = read_episode(folder)
            buffer = replay_buffer(env, ep, index)
            replayed = bool(buffer.infos["success"][-1])
            if replayed != ep.success:
                raise DatasetError(
                    f"{folder}: replaying its actions gives success={replayed}, the dataset says "
                    f"{ep.success}: this simulator does not reproduce the dataset (MuJoCo version?)"
                )
            buffers.append(buffer)
            seeds.append(ep.seed)
        dataset = minari.create_dataset_from_buffers(
            dataset_id=name,
            buffer=buffers,
            env=spec,  # names the env by id, not by its YAML's path on this machine
            eval_env=spec,
            algorithm_name="d2a-bench scripted expert (mink IK)",
            author="d2a-bench",
            code_permalink="https://github.com/d2a-bench/d2a-bench",
            description=(
                f"{env_id} expert demonstrations exported from a d2a-bench dataset: {len(seeds)} "
                f"successful episodes, seeds {min(seeds)}..{max(seeds)}."
            ),
            requirements=[f"d2a-bench=={version}", "mujoco>=4.0,<4.1"],
            data_format="hdf5",
        )
    finally:
        env.close()
    dataset.storage.update_metadata(
        {
            "d2a_bench_version": version,
            "d2a_versions": dict(manifest.get("versions", {})),
            "d2a_seeds": [int(s) for s in seeds],
            "d2a_expert_success_rate": float(manifest["expert_success_rate"]),
            "d2a_dataset_card": (Path(root) / "card.md").read_text()
            if (Path(root) / "card.md").is_file()
            else "",
        }
    )
    path = Path(dataset.storage.data_path).parent
    size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return MinariExport(name, path, len(seeds), time.monotonic() - start, size)


def check_minari_dataset(name: str) -> list[str]:
    """Replays every episode's stored actions in the recovered env; the episodes whose final
    success differs from the recorded one (empty: all reproduce)."""
    minari = _minari()
    import d2a_bench  # noqa: F401  (registers the env ids)

    dataset = minari.load_dataset(name)
    env = dataset.recover_environment()
    bad = []
    try:
        metadata = list(dataset.storage.get_episode_metadata(range(dataset.total_episodes)))
        for episode, meta in zip(dataset.iterate_episodes(), metadata, strict=True):
            env.reset(seed=int(meta["seed"]))
            info: dict[str, Any] = {}
            for action in episode.actions:
                _, _, _, _, info = env.step(action)
            if bool(info["success"]) != bool(episode.infos["success"][-1]):
                bad.append(f"episode {episode.id} (seed {meta['seed']})")
    finally:
        env.close()
    return bad

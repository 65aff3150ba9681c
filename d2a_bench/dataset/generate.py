"""``d2a-bench generate``: expert demonstrations into a dataset folder, in parallel.

The episodes are cut into shards (seed blocks) that an executor runs: local
spawned processes by default, or Ray tasks on a cluster (each worker with its
own env and renderer). Episodes are written atomically, so an interrupted run
or a killed worker leaves no half episode; a shard that is run again skips its
finished episodes, and running the same command again resumes the dataset.
Only this process writes the index files, once every shard is in.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from d2a_bench.checks import check_count
from d2a_bench.dataset import layout as L
from d2a_bench.dataset.writer import EpisodeSummary, prepare_root, write_episode, write_index
from d2a_bench.executors import ExecutorLike, Job, Shard, Stage, owned, plan_shards, worker_state
from d2a_bench.outdir import remove_stale_temporaries
from d2a_bench.registration import get_env_config
from d2a_bench.versions import versions


def _generate_shard(shard: Shard, previous: None = None) -> list[EpisodeSummary]:
    """Records and writes the shard's episodes, skipping those already on disk (idempotent)."""
    from d2a_bench.rollout import record_episode

    state = worker_state()
    root, base_seed = Path(state["args"]["root"]), state["args"]["base_seed"]
    summaries = []
    for index in shard.indices:
        summary = _finished_episode(root, index)
        if summary is None:
            episode = record_episode(state["env"], base_seed + index, state["expert"])
            summary = write_episode(root, index, episode)
        summaries.append(summary)
    return summaries


def _summary(root: Path, folder: Path) -> EpisodeSummary | None:
    sums, meta = folder / L.CHECKSUM_FILE, folder / "episode.json"
    if not (sums.is_file() and meta.is_file()):
        return None  # not finished (cannot happen with atomic writes, but be safe)
    try:
        low = json.loads(meta.read_text())
        return EpisodeSummary(
            index=int(folder.name.split("_")[1]),
            seed=int(low["seed"]),
            success=bool(low["success"]),
            path=str(folder.relative_to(root)),
            prompt=low["prompt"],
            checksums=json.loads(sums.read_text()),
        )
    except (ValueError, KeyError, IndexError):
        return None  # unreadable: regenerate it


def _finished_episode(root: Path, index: int) -> EpisodeSummary | None:
    for success in (True, False):
        summary = _summary(root, L.episode_dir(root, index, success))
        if summary is not None:
            return summary
    return None


def _existing(root: Path) -> dict[int, EpisodeSummary]:
    """Finished episodes already in the folder (both successful and failed)."""
    found = {}
    for folder in [*root.glob("episode_*"), *(root / L.FAILED_DIR).glob("episode_*")]:
        summary = _summary(root, folder)
        if summary is not None:
            found[summary.index] = summary
    return found


def generate_dataset(
    env_id: str,
    episodes: int,
    seed: int,
    out: Path,
    workers: int = 1,
    progress: bool = True,
    *,
    executor: ExecutorLike = None,
    shard_size: int | None = None,
) -> dict[str, Any]:
    """Generates episodes ``0 .. episodes-1`` (seeds ``seed + i``) into ``out``.

    Args:
        workers: Local worker processes (when no ``executor`` is given).
        executor: Where the shards run: an executor, a factory of one, or None for a local
            pool of ``workers`` (see :data:`d2a_bench.executors.ExecutorLike`).
        shard_size: Episodes a task (None: the executor's default, see
            :meth:`d2a_bench.executors.Executor.default_shard_size`).

    Returns:
        The dataset manifest (see :mod:`d2a_bench.dataset.layout`).

    Raises:
        InvalidArgumentError: for a bad count or seed.
        UnknownEnvError: for an unknown env id.
        DatasetError: if ``out`` cannot hold this dataset.
    """
    check_count("--episodes", episodes)
    check_count("--seed", seed, minimum=0)
    check_count("--workers", workers)
    if shard_size is not None:
        check_count("--shard-size", shard_size)
    config = get_env_config(env_id)
    out = Path(out)
    prepare_root(out, config, seed)
    summaries = _existing(out)
    todo = [i for i in range(episodes) if i not in summaries]
    job = Job(
        env_id,
        {"root": str(out), "base_seed": seed},
        (Stage("generate", _generate_shard),),
        desc=f"generate {env_id}",
    )
    with owned(executor, workers) as runner:
        shards = plan_shards(todo, shard_size or runner.default_shard_size(len(todo)))
        for _, done in runner.execute(job, shards, total=episodes, progress=progress):
            summaries.update((s.index, s) for s in done)
    # Every writer has finished: what a killed one left can go.
    remove_stale_temporaries(out)
    remove_stale_temporaries(out / L.FAILED_DIR)
    return write_index(out, config, seed, list(summaries.values()), versions())

"""``d2a-bench generate``: expert demonstrations into a dataset folder, in parallel.

Workers are spawned processes, each with its own env and renderer. Episodes are
written atomically, so an interrupted run leaves no half episode, and running
the same command again resumes it, skipping the finished episodes.
"""

from __future__ import annotations

import json
import multiprocessing as mp
from pathlib import Path
from typing import Any

from tqdm import tqdm

from d2a_bench.dataset import layout as L
from d2a_bench.dataset.writer import EpisodeSummary, prepare_root, write_episode, write_index
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.registration import get_env_config
from d2a_bench.versions import versions

_worker: dict[str, Any] = {}


def check_count(name: str, value: Any, minimum: int = 1) -> int:
    """Counts from the command line or from code must be integers >= minimum."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InvalidArgumentError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


def _init_worker(env_id: str, root: str, base_seed: int) -> None:
    import d2a_bench  # registers the env ids in the spawned process
    from d2a_bench.experts import PickPlaceExpert

    env = d2a_bench.make_env(env_id)
    _worker.update(env=env, expert=PickPlaceExpert(env), root=Path(root), base_seed=base_seed)


def _run_one(index: int) -> EpisodeSummary:
    from d2a_bench.rollout import record_episode

    episode = record_episode(_worker["env"], _worker["base_seed"] + index, _worker["expert"])
    return write_episode(_worker["root"], index, episode)


def _existing(root: Path) -> dict[int, EpisodeSummary]:
    """Finished episodes already in the folder (both successful and failed)."""
    found = {}
    for folder in [*root.glob("episode_*"), *(root / L.FAILED_DIR).glob("episode_*")]:
        sums, meta = folder / L.CHECKSUM_FILE, folder / "episode.json"
        if not (sums.is_file() and meta.is_file()):
            continue  # not finished (cannot happen with atomic writes, but be safe)
        try:
            low = json.loads(meta.read_text())
            index = int(folder.name.split("_")[1])
            found[index] = EpisodeSummary(
                index=index,
                seed=int(low["seed"]),
                success=bool(low["success"]),
                path=str(folder.relative_to(root)),
                prompt=low["prompt"],
                checksums=json.loads(sums.read_text()),
            )
        except (ValueError, KeyError, IndexError):
            continue  # unreadable: regenerate it
    return found


def generate_dataset(
    env_id: str, episodes: int, seed: int, out: Path, workers: int = 1, progress: bool = True
) -> dict[str, Any]:
    """Generates episodes ``0 .. episodes-1`` (seeds ``seed + i``) into ``out``.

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
    config = get_env_config(env_id)
    out = Path(out)
    prepare_root(out, config, seed)
    summaries = _existing(out)
    todo = [i for i in range(episodes) if i not in summaries]
    bar = tqdm(
        total=episodes,
        initial=episodes - len(todo),
        desc=f"generate {env_id}",
        unit="ep",
        disable=not progress,
        dynamic_ncols=True,
    )
    try:
        if todo and workers == 1:
            _init_worker(env_id, str(out), seed)
            for index in todo:
                summaries[index] = _run_one(index)
                bar.update()
            _worker.clear()
        elif todo:
            ctx = mp.get_context("spawn")
            with ctx.Pool(min(workers, len(todo)), _init_worker, (env_id, str(out), seed)) as pool:
                for summary in pool.imap_unordered(_run_one, todo):
                    summaries[summary.index] = summary
                    bar.update()
    finally:
        bar.close()
    return write_index(out, config, seed, list(summaries.values()), versions())

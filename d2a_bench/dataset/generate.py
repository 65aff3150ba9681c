"""``d2a-bench generate``: expert demonstrations into a dataset folder, in parallel.

Workers are spawned processes, each with its own env and renderer. Episodes are
written atomically, so an interrupted run leaves no half episode, and running
the same command again resumes it, skipping the finished episodes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from d2a_bench.checks import check_count
from d2a_bench.dataset import layout as L
from d2a_bench.dataset.writer import EpisodeSummary, prepare_root, write_episode, write_index
from d2a_bench.parallel import run_indexed, worker_state
from d2a_bench.registration import get_env_config
from d2a_bench.versions import versions


def _run_one(index: int) -> EpisodeSummary:
    from d2a_bench.rollout import record_episode

    state = worker_state()
    root, base_seed = state["args"]["root"], state["args"]["base_seed"]
    episode = record_episode(state["env"], base_seed + index, state["expert"])
    return write_episode(Path(root), index, episode)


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
    results = run_indexed(
        env_id,
        _run_one,
        todo,
        workers=workers,
        args={"root": str(out), "base_seed": seed},
        desc=f"generate {env_id}",
        total=episodes,
        progress=progress,
    )
    for summary in results:
        summaries[summary.index] = summary
    return write_index(out, config, seed, list(summaries.values()), versions())

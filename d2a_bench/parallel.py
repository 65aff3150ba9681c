"""Runs per-episode work in spawned worker processes, each with its own env.

Used by ``generate`` and ``export-cases``: every worker makes one env and one
expert (and so one renderer) when it starts, then handles indices one at a
time. With one worker everything runs in this process.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from tqdm import tqdm

T = TypeVar("T")

_worker: dict[str, Any] = {}


def worker_state() -> dict[str, Any]:
    """This process's env (``env``), expert (``expert``) and task arguments (``args``)."""
    return _worker


def _init(env_id: str, args: dict[str, Any]) -> None:
    import d2a_bench  # registers the env ids in a spawned process
    from d2a_bench.experts import PickPlaceExpert

    env = d2a_bench.make_env(env_id)
    _worker.update(env=env, expert=PickPlaceExpert(env), args=args)


def _close() -> None:
    env = _worker.pop("env", None)
    if env is not None:
        env.close()
    _worker.clear()


def run_indexed(
    env_id: str,
    fn: Callable[[int], T],
    indices: Sequence[int],
    *,
    workers: int,
    args: dict[str, Any],
    desc: str,
    total: int | None = None,
    progress: bool = True,
    postfix: Callable[[T], str] | None = None,
    unit: str = "ep",
) -> Iterator[T]:
    """Yields ``fn(i)`` for each index as it finishes (in any order).

    Args:
        env_id: Env every worker makes.
        fn: A module-level function (picklable) that reads :func:`worker_state`.
        indices: The indices to run.
        workers: Processes; 1 runs in this process.
        args: Handed to every worker as ``worker_state()["args"]``.
        desc: Progress bar label.
        total: Bar length when some indices were done before (resume).
        progress: Show the bar.
        postfix: Called with each result; what it returns is shown after the bar.
        unit: What one index is, for the bar.
    """
    total = len(indices) if total is None else total
    bar = tqdm(
        total=total,
        initial=total - len(indices),
        desc=desc,
        unit=unit,
        disable=not progress,
        dynamic_ncols=True,
    )
    try:
        if not indices:
            return
        if workers == 1:
            _init(env_id, args)
            try:
                for i in indices:
                    result = fn(i)
                    if postfix is not None:
                        bar.set_postfix_str(postfix(result), refresh=False)
                    yield result
                    bar.update()
            finally:
                _close()
        else:
            ctx = mp.get_context("spawn")
            with ctx.Pool(min(workers, len(indices)), _init, (env_id, args)) as pool:
                for result in pool.imap_unordered(fn, indices):
                    if postfix is not None:
                        bar.set_postfix_str(postfix(result), refresh=False)
                    yield result
                    bar.update()
    finally:
        bar.close()

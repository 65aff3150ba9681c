"""The default executor: a pool of spawned processes on this machine (or this process alone)."""

from __future__ import annotations

import functools
import multiprocessing as mp
import os
import sys
from collections.abc import Iterator, Sequence
from typing import Any

from d2a_bench.checks import check_count
from d2a_bench.executors.base import Executor, Job
from d2a_bench.executors.shards import Shard
from d2a_bench.executors.worker import close_worker, run_all_stages


class LocalExecutor(Executor):
    """``workers`` spawned processes, each running whole shards (all stages) one at a time.

    With one worker everything runs in this process. Processes are spawned,
    never forked, so no renderer is created before a fork (MuJoCo's EGL
    context does not survive one).
    """

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        self.workers = check_count("--workers", workers)

    def describe(self) -> dict[str, Any]:
        return {"executor": self.name, "workers": self.workers}

    def run(self, job: Job, shards: Sequence[Shard]) -> Iterator[tuple[Shard, Any]]:
        if self.workers == 1:
            try:
                for shard in shards:
                    yield run_all_stages(job, shard)
            finally:
                close_worker()
            return
        ctx = mp.get_context("spawn")
        with ctx.Pool(
            min(self.workers, len(shards)), initializer=_end_with_parent, initargs=(os.getpid(),)
        ) as pool:
            yield from pool.imap_unordered(functools.partial(run_all_stages, job), shards)


def _end_with_parent(parent_pid: int) -> None:
    """Pool initializer: the worker ends at once, quietly, when the process that started it dies.

    Without it a worker whose parent was killed (``kill -9``) finishes its shard
    and dies on a broken pipe, printing tracebacks. Linux only (``prctl``); elsewhere
    the worker ends at its next result, as before.
    """
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        pr_set_pdeathsig = 1
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGKILL)
    if os.getppid() != parent_pid:  # it died before prctl took effect
        os._exit(1)

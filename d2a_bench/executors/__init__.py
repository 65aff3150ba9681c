"""Where shard tasks run: a local process pool (the default) or a Ray cluster.

``generate`` and ``evaluate`` split their episode indices into shards
(:func:`plan_shards`), describe the work as a :class:`Job` of idempotent,
atomically-writing stages, and hand both to an executor from
:func:`make_executor`. Whichever executor runs a job, the outputs are the same
bytes.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.executors.base import Executor, Job, Stage
from d2a_bench.executors.local import LocalExecutor
from d2a_bench.executors.shards import Shard, plan_shards
from d2a_bench.executors.worker import worker_state

EXECUTORS = ("local", "ray")


def make_executor(
    name: str = "local",
    workers: int | None = None,
    *,
    address: str | None = None,
    connect_timeout_s: float | None = None,
) -> Executor:
    """The executor ``name`` with ``workers`` at a time.

    Raises:
        InvalidArgumentError: for an unknown name, or ``address`` without Ray.
        MissingExtraError: for ``ray`` without the ``d2a-bench[ray]`` extra.
        ExecutorError: when a Ray cluster cannot be reached.
    """
    if name not in EXECUTORS:
        raise InvalidArgumentError(f"unknown executor {name!r}; known: {', '.join(EXECUTORS)}")
    if name == "local":
        if address is not None:
            raise InvalidArgumentError("--address is for --executor ray")
        return LocalExecutor(1 if workers is None else workers)
    from d2a_bench.executors.ray_cluster import DEFAULT_CONNECT_TIMEOUT_S, RayExecutor

    if workers is not None:
        from d2a_bench.checks import check_count

        check_count("--workers", workers)
    timeout = DEFAULT_CONNECT_TIMEOUT_S if connect_timeout_s is None else connect_timeout_s
    return RayExecutor(workers, address, connect_timeout_s=timeout)


ExecutorLike = Executor | Callable[[], Executor] | None
"""What ``generate_dataset`` and ``evaluate`` take: an open executor (its owner closes
it), a factory they call once their arguments are checked (they close what it
makes), or None for a local pool."""


@contextlib.contextmanager
def owned(executor: ExecutorLike, workers: int) -> Iterator[Executor]:
    """The executor to run on: ``executor`` as it is, or one made here and closed after use."""
    if isinstance(executor, Executor):
        yield executor
        return
    with executor() if executor is not None else LocalExecutor(workers) as made:
        yield made


__all__ = [
    "EXECUTORS",
    "Executor",
    "ExecutorLike",
    "Job",
    "LocalExecutor",
    "Shard",
    "Stage",
    "make_executor",
    "owned",
    "plan_shards",
    "worker_state",
]

"""What runs inside a worker process, whichever executor started it.

Every worker keeps one env and one expert (and so one renderer) for as long as
it runs tasks of the same job, and builds them lazily on its first shard: a
local pool process, a Ray worker and this process (one local worker) all do
the same, which is what makes their outputs identical.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from d2a_bench.executors.base import Job
    from d2a_bench.executors.shards import Shard

_state: dict[str, Any] = {}


def worker_state() -> dict[str, Any]:
    """This process's env (``env``), expert (``expert``), job arguments (``args``) and caches."""
    return _state


def _ensure(job: Job) -> None:
    key = json.dumps([job.env_id, job.args], sort_keys=True, default=str)
    if _state.get("key") == key:
        return
    close_worker()
    import d2a_bench  # registers the env ids in a fresh process
    from d2a_bench.allocator import keep_freed_memory

    keep_freed_memory()  # in every executor's worker (d2a_bench.allocator says why)
    from d2a_bench.experts import PickPlaceExpert

    if job.torch_threads is not None:
        # Results depend on torch's thread count in the last bits, so every
        # executor pins it alike (Ray would give 1, a pool process all cores).
        import torch

        _state["restore_threads"] = torch.get_num_threads()
        torch.set_num_threads(job.torch_threads)
    env = d2a_bench.make_env(job.env_id)
    _state.update(key=key, env=env, expert=PickPlaceExpert(env), args=job.args)


def close_worker() -> None:
    """Closes this process's env and forgets the job (a no-op when none is open)."""
    env = _state.pop("env", None)
    if env is not None:
        env.close()
    threads = _state.pop("restore_threads", None)
    if threads is not None:
        import torch

        torch.set_num_threads(threads)
    _state.clear()


def run_stage(job: Job, stage: int, shard: Shard, previous: Any = None) -> Any:
    """Runs stage ``stage`` of ``job`` on ``shard`` in this process; returns what the stage returns."""
    _ensure(job)
    return job.stages[stage].run(shard, previous)


def run_all_stages(job: Job, shard: Shard) -> tuple[Shard, Any]:
    """Runs every stage of ``job`` on ``shard`` in turn (the local executor's task)."""
    result = None
    for stage in range(len(job.stages)):
        result = run_stage(job, stage, shard, result)
    return shard, result

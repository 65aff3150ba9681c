"""The executor interface: jobs of shard tasks, and what runs them.

A :class:`Job` is a list of stages, each a module-level function
``run(shard, previous) -> result`` that a worker calls with the result of the
shard's previous stage. Every stage must be idempotent (re-running it on a
shard that was half done finishes the shard and changes nothing that was
finished) and must write its outputs atomically, so that whatever kills a
worker costs only the shard it held. Executors decide where and how many at a
time; they never change what a stage computes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from d2a_bench.executors.shards import Shard

StageFn = Callable[[Shard, Any], Any]


@dataclass(frozen=True)
class Stage:
    """One kind of task of a job, with the resources a task of it holds.

    Attributes:
        name: For messages ("generate", "score").
        run: Module-level function ``run(shard, previous)``; it reads
            :func:`d2a_bench.executors.worker.worker_state`.
        cpus: CPUs a task holds (Ray's ``num_cpus``; the local pool runs one task a process).
        gpus: GPUs a task holds (Ray's ``num_gpus``); 0 for simulator work.
    """

    name: str
    run: StageFn
    cpus: float = 1.0
    gpus: float = 0.0


@dataclass(frozen=True)
class Job:
    """Stages to run on every shard, in order, in workers that make ``env_id``.

    Attributes:
        env_id: The env every worker makes once.
        args: JSON-ready arguments every worker reads as ``worker_state()["args"]``.
        stages: Run in this order on each shard; a shard is done when the last one returns.
        torch_threads: Torch threads every worker uses (None: leave torch alone).
    """

    env_id: str
    args: dict[str, Any]
    stages: tuple[Stage, ...]
    torch_threads: int | None = None
    desc: str = field(default="", compare=False)


class Executor(ABC):
    """Runs the shards of a job somewhere and hands back each shard's result."""

    name: str = "executor"
    places_by_resources: bool = False
    """Whether a stage's ``cpus``/``gpus`` decide where its tasks run (Ray), so that a job
    gains from splitting GPU work and CPU work into stages of their own."""

    @abstractmethod
    def run(self, job: Job, shards: Sequence[Shard]) -> Iterator[tuple[Shard, Any]]:
        """Yields ``(shard, result of its last stage)`` as shards finish, in any order."""

    def default_shard_size(self, todo: int) -> int:
        """The shard size when none is asked for, for ``todo`` items still to do."""
        return 1

    def describe(self) -> dict[str, Any]:
        """How this executor ran a job, for the record (``results.json``'s ``timing``)."""
        return {"executor": self.name}

    def close(self) -> None:
        """Releases what the executor holds (processes, a cluster connection)."""
        return None

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def execute(
        self,
        job: Job,
        shards: Sequence[Shard],
        *,
        total: int,
        unit: str = "ep",
        progress: bool = True,
        postfix: Callable[[Any], str] | None = None,
    ) -> Iterator[tuple[Shard, Any]]:
        """:meth:`run` with a progress bar over ``total`` items (those not in ``shards`` count as done)."""
        todo = sum(s.size for s in shards)
        bar = tqdm(
            total=total,
            initial=total - todo,
            desc=job.desc,
            unit=unit,
            disable=not progress,
            dynamic_ncols=True,
        )
        try:
            if not shards:
                return
            for shard, result in self.run(job, shards):
                if postfix is not None:
                    bar.set_postfix_str(postfix(result), refresh=False)
                yield shard, result
                bar.update(shard.size)
        finally:
            bar.close()

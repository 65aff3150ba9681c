"""The Ray executor: shards as Ray tasks on a local or remote Ray cluster.

Each stage of a shard is one Ray task holding the stage's CPUs and GPUs, so a
method's video generation can ask for a GPU while scoring stays on CPUs; a
shard's later stage is handed the earlier one's result, so Ray runs them in
order and may place them on different nodes. A task whose worker dies (a
killed process, a preempted node) is re-run by Ray up to ``max_retries`` times;
stages are idempotent and write atomically, so the re-run only finishes the
shard. Outputs go to the job's folder, which on a cluster must be a path every
node sees (a shared filesystem).
"""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator, Sequence
from typing import Any

from d2a_bench.errors import D2AError, ExecutorError, MissingExtraError
from d2a_bench.executors.base import Executor, Job
from d2a_bench.executors.shards import Shard
from d2a_bench.executors.worker import run_stage

DEFAULT_CONNECT_TIMEOUT_S = 15.0
"""How long to wait for a Ray head to answer before giving up [s]."""

MAX_DEFAULT_SHARD = 10
"""The largest shard picked by default (a re-run after a lost node redoes at most this many)."""

_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
"""A gRPC client's first bytes (the HTTP/2 preface and an empty SETTINGS frame)."""


def import_ray() -> Any:
    """Ray, or an error naming the extra that installs it."""
    try:
        import ray
    except ImportError as exc:
        raise MissingExtraError(
            "--executor ray needs Ray, which is an optional extra: pip install 'd2a-bench[ray]'"
        ) from exc
    return ray


def _host_port(address: str) -> tuple[str, int]:
    bare = address.removeprefix("ray://")
    host, sep, port = bare.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ExecutorError(f"--address {address!r} is not HOST:PORT (or ray://HOST:PORT, or auto)")
    return host.strip("[]"), int(port)


def check_answers(address: str, timeout_s: float) -> None:
    """Fails unless a gRPC server (a Ray head or Ray client server) answers at ``address`` in time.

    Ray itself would retry a dead address for minutes; this probe opens a TCP
    connection and checks that the other end speaks HTTP/2, all within ``timeout_s``.

    Raises:
        ExecutorError: naming the address, what happened and what to do.
    """
    host, port = _host_port(address)
    hint = (
        "start a head node with `ray start --head --port=6379` and pass its HOST:PORT, "
        "or drop --address to start a Ray instance on this machine"
    )
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as conn:
            conn.settimeout(timeout_s)
            conn.sendall(_HTTP2_PREFACE)
            reply = conn.recv(9)
    except TimeoutError as exc:
        raise ExecutorError(f"no Ray cluster answers at {address} within {timeout_s:g} s; {hint}") from exc
    except OSError as exc:
        raise ExecutorError(f"no Ray cluster answers at {address} ({exc.strerror or exc}); {hint}") from exc
    if len(reply) < 4 or reply[3] != 4:  # an HTTP/2 server opens with a SETTINGS frame (type 4)
        raise ExecutorError(f"{address} answers, but not as a Ray head (no gRPC server there); {hint}")


def _ray_stage(job: Job, stage: int, shard: Shard, previous: Any = None) -> Any:
    """The body of every Ray task (module level, so Ray pickles it by reference)."""
    return run_stage(job, stage, shard, previous)


class RayExecutor(Executor):
    """Shards as Ray tasks.

    Args:
        workers: Shards in flight at a time (None: as many as the cluster's
            resources allow). Without ``address`` it is also the CPU count of
            the Ray instance started on this machine (default: all cores).
        address: ``HOST:PORT`` of a Ray head, ``ray://HOST:PORT`` of a Ray
            client server, or ``auto`` for the cluster this machine belongs to;
            None starts a private Ray instance here (and stops it on close).
            A Ray already initialised in this process is used as it is.
        connect_timeout_s: How long a head may take to answer [s].
        max_retries: How often Ray re-runs a task whose worker died.
    """

    name = "ray"
    places_by_resources = True

    def __init__(
        self,
        workers: int | None = None,
        address: str | None = None,
        *,
        connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
        max_retries: int = 3,
    ) -> None:
        ray = import_ray()
        self._ray = ray
        self.workers = workers
        self.address = address
        self.max_retries = max_retries
        self._owns = False
        if not ray.is_initialized():
            self._connect(workers, address, connect_timeout_s)
        self._task = ray.remote(_ray_stage)

    def _connect(self, workers: int | None, address: str | None, connect_timeout_s: float) -> None:
        ray = self._ray
        options: dict[str, Any] = {"log_to_driver": False}
        if address is None:
            options.update(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False)
        else:
            if address != "auto":
                check_answers(address, connect_timeout_s)
            options["address"] = address
        # ray.init must run on the main thread (the driver dies on a worker thread), so it
        # cannot be given up on; the probe above is what bounds a dead address in time.
        try:
            ray.init(**options)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            hint = (
                ""
                if address is None
                else f"; check that the head runs Ray {ray.__version__} and, if it uses token "
                "authentication, that RAY_AUTH_TOKEN or ~/.ray/auth_token holds its token here"
            )
            raise ExecutorError(
                f"Ray could not start or connect to {address or 'a local instance'}: {exc}{hint}"
            ) from exc
        self._owns = True

    def default_shard_size(self, todo: int) -> int:
        """About eight shards a worker, at most :data:`MAX_DEFAULT_SHARD` items: a short idle tail."""
        slots = self.workers or max(1, int(self._ray.cluster_resources().get("CPU", 1)))
        return max(1, min(MAX_DEFAULT_SHARD, -(-todo // (8 * slots))))

    def describe(self) -> dict[str, Any]:
        return {"executor": self.name, "workers": self.workers, "address": self.address}

    def _submit(self, job_ref: Any, job: Job, shard: Shard) -> Any:
        ref = None
        for i, stage in enumerate(job.stages):
            task = self._task.options(
                num_cpus=stage.cpus,
                num_gpus=stage.gpus,
                max_retries=self.max_retries,
                name=f"d2a-{stage.name}-{shard.label}",
            )
            ref = task.remote(job_ref, i, shard, ref)
        return ref

    def _check_feasible(self, job: Job) -> None:
        """Refuses stages the cluster has too few CPUs or GPUs for (Ray would wait forever)."""
        have = self._ray.cluster_resources()
        for stage in job.stages:
            for kind, need in (("CPU", stage.cpus), ("GPU", stage.gpus)):
                if need > have.get(kind, 0.0):
                    raise ExecutorError(
                        f"each {stage.name} task asks for {need:g} {kind}(s), but the Ray cluster has "
                        f"{have.get(kind, 0.0):g}; add such nodes (start them first if the cluster "
                        "autoscales) or ask for less (--generation-gpus)"
                    )

    def run(self, job: Job, shards: Sequence[Shard]) -> Iterator[tuple[Shard, Any]]:
        ray = self._ray
        self._check_feasible(job)
        job_ref = ray.put(job)
        queue = list(shards)[::-1]
        cap = self.workers or len(queue)
        pending: dict[Any, Shard] = {}
        try:
            while queue or pending:
                while queue and len(pending) < cap:
                    shard = queue.pop()
                    pending[self._submit(job_ref, job, shard)] = shard
                done, _ = ray.wait(list(pending), num_returns=1)
                shard = pending.pop(done[0])
                yield shard, self._get(done[0], shard)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def _get(self, ref: Any, shard: Shard) -> Any:
        ray = self._ray
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            cause = getattr(exc, "cause", None)
            if isinstance(cause, D2AError):
                raise cause from None
            raise ExecutorError(f"shard {shard.label} failed on a Ray worker: {exc}") from exc
        except ray.exceptions.RayError as exc:  # a worker or node lost more often than retried
            raise ExecutorError(
                f"shard {shard.label} was lost {self.max_retries + 1} times ({type(exc).__name__}); "
                "finished shards are kept: re-run the same command to resume"
            ) from exc

    def close(self) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
        self._owns = False

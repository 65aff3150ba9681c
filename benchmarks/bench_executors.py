"""Ray's overhead on ``generate``: episodes per minute on Ray beside the local pool, by shard size.

python benchmarks/bench_executors.py [--episodes 48] [--workers 1 2] [--shard-sizes 1 2 4 8 16]
    [--repeats 1]

For each worker count W, the local pool (W spawned processes, or this process
for W = 1; one episode a task) generates the episodes, then a fresh private Ray
instance with W CPUs generates them once per shard size. Every run writes a
new dataset of the same seeds, and its wall time covers the whole
``generate_dataset`` call: worker start-up (cold in both: a new pool, a new Ray
instance whose workers have imported nothing yet), env construction, every
episode and the index. Starting the Ray instance (``ray.init``) is a one-off
cost per cluster, timed apart and left out of the rates. Overhead is Ray's wall
time over the local pool's at the same W, minus 1; the summary gives the
smallest shard size at which it is under 5 %. With ``--repeats R`` each wall
time is the fastest of R runs. Shards of more than N / W episodes leave workers
idle at the end (too few shards to share out), which is not per-task overhead.

Differences of a few per cent between runs are this machine's noise, so the
script also measures the executor's cost per task directly: ``--tasks T``
shards whose stage does nothing, through the same ``RayExecutor`` on a warm
instance, give the seconds a task costs; divided by the seconds an episode
takes (the local pool's wall time x W / N) it gives the overhead at each shard
size, noise-free, and the shard size from which it is under 5 %.
``--overhead-only`` skips the generation runs (it then times 8 episodes per W
for the seconds per episode).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

THRESHOLD = 0.05
"""The overhead the issue asks about: below 5 %."""


def _once(env: str, episodes: int, executor: Any, shard_size: int) -> float:
    from d2a_bench.dataset.generate import generate_dataset

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        generate_dataset(
            env, episodes, 0, Path(tmp) / "ds", executor=executor, shard_size=shard_size, progress=False
        )
        return time.perf_counter() - start


def _nothing(shard: Any, previous: Any = None) -> None:
    """A stage that does no work: what is left is the executor's cost per task."""
    return None


def _task_cost(env: str, workers: int, tasks: int) -> float:
    """Seconds a shard task costs on a warm Ray instance with ``workers`` CPUs (no work in it)."""
    import ray

    from d2a_bench.executors import Job, Shard, Stage
    from d2a_bench.executors.ray_cluster import RayExecutor

    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        executor = RayExecutor(workers)
        job = Job(env, {"bench": "task cost"}, (Stage("nothing", _nothing),))
        for _ in executor.run(job, [Shard((i,)) for i in range(4 * workers)]):
            pass  # warm: every worker has imported everything and made its env
        start = time.perf_counter()
        for _ in executor.run(job, [Shard((i,)) for i in range(tasks)]):
            pass
        return (time.perf_counter() - start) * workers / tasks
    finally:
        ray.shutdown()


def _local(env: str, episodes: int, workers: int, repeats: int) -> float:
    from d2a_bench.executors import LocalExecutor

    return min(_once(env, episodes, LocalExecutor(workers), 1) for _ in range(repeats))


def _ray(env: str, episodes: int, workers: int, shard_size: int, repeats: int) -> tuple[float, float]:
    """(fastest wall time [s], its ray.init time [s]) over fresh Ray instances."""
    import ray

    from d2a_bench.executors.ray_cluster import RayExecutor

    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        startup = time.perf_counter() - start
        try:
            runs.append((_once(env, episodes, RayExecutor(workers), shard_size), startup))
        finally:
            ray.shutdown()
    return min(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=48)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    parser.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--shard-sizes", type=int, nargs="*", default=[1, 2, 4, 8, 16])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--tasks", type=int, default=400)
    parser.add_argument("--overhead-only", action="store_true")
    args = parser.parse_args()
    n = args.episodes
    if args.overhead_only:
        _report_task_cost(args.env, args.workers, args.tasks, args.shard_sizes, {})
        return
    rows: list[tuple[str, int, int, float, float | None, float | None]] = []
    below: dict[int, int | None] = {}
    for workers in args.workers:
        local = _local(args.env, n, workers, args.repeats)
        rows.append(("local pool", workers, 1, local, None, None))
        below[workers] = None
        for size in args.shard_sizes:
            wall, startup = _ray(args.env, n, workers, size, args.repeats)
            overhead = wall / local - 1
            rows.append(("ray", workers, size, wall, overhead, startup))
            if overhead < THRESHOLD and below[workers] is None:
                below[workers] = size
        print(f"done: {workers} worker(s)", flush=True)

    print(f"\ngenerate {args.env}: {n} episodes (seeds 0..{n - 1}), fastest of {args.repeats} run(s) each")
    print(
        "| executor | workers | shard size | shards | wall [s] | episodes/min | overhead vs local pool "
        "| ray.init [s] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, workers, size, wall, overhead, startup in rows:
        shown = "" if overhead is None else f"{100 * overhead:+.1f} %"
        init = "" if startup is None else f"{startup:.1f}"
        shards = -(-n // size)
        rate = 60 * n / wall
        print(f"| {name} | {workers} | {size} | {shards} | {wall:.1f} | {rate:.1f} | {shown} | {init} |")
    print()
    for workers in args.workers:
        size = below[workers]
        found = f"from shard size {size}" if size is not None else f"at none of {args.shard_sizes}"
        print(f"- {workers} worker(s): measured overhead first below {100 * THRESHOLD:.0f} % {found}")
    local_s = {w: wall * w / n for name, w, _, wall, _, _ in rows if name == "local pool"}
    _report_task_cost(args.env, args.workers, args.tasks, args.shard_sizes, local_s)


def _report_task_cost(
    env: str, workers_list: list[int], tasks: int, sizes: list[int], episode_s: dict[int, float]
) -> None:
    """Prints the cost per task and what it is as a share of a shard's work, by shard size."""
    print(f"\nCost of one Ray task (no work in it; {tasks} tasks on a warm instance):")
    columns = " | ".join(f"size {s}" for s in sizes)
    print(f"| workers | per task [ms] | s per episode (local pool) | {columns} |")
    print("|---|---|---|" + "---|" * len(sizes))
    for workers in workers_list:
        if workers not in episode_s:
            episode_s[workers] = _local(env, 8, workers, 1) * workers / 8
        cost = _task_cost(env, workers, tasks)
        shares = [cost / (size * episode_s[workers]) for size in sizes]
        cells = " | ".join(f"{100 * x:.2f} %" for x in shares)
        print(f"| {workers} | {1000 * cost:.2f} | {episode_s[workers]:.3f} | {cells} |")
        first = next((size for size, x in zip(sizes, shares, strict=True) if x < THRESHOLD), None)
        print(f"  -> below {100 * THRESHOLD:.0f} % from shard size {first}", flush=True)


if __name__ == "__main__":
    main()

"""Ray's overhead on ``generate``: episodes per minute on Ray beside the local pool, by shard size.

python benchmarks/bench_executors.py [--episodes 48] [--workers 1 2] [--shard-sizes 1 2 4 8 16]
    [--repeats 1]

For each worker count W, the local pool (W spawned processes, one episode a
task) generates the episodes, then a private Ray instance with W CPUs
generates them once per shard size; every run writes a fresh dataset of the
same seeds, and its wall time covers the whole ``generate_dataset`` call
(worker start-up, env construction, every episode, the index). Starting the
Ray instance itself is a one-off cost per cluster, so it is timed apart and
left out of the rates. Overhead is Ray's wall time over the local pool's at the
same W, minus 1; the table ends with the smallest shard size at which it is
under 5 %. With --repeats R, each run's wall time is the fastest of R.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

THRESHOLD = 0.05
"""The overhead the issue asks about: below 5 %."""


def _timed(env: str, episodes: int, executor: Any, shard_size: int, repeats: int) -> float:
    from d2a_bench.dataset.generate import generate_dataset

    best = float("inf")
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            generate_dataset(
                env, episodes, 0, Path(tmp) / "ds", executor=executor, shard_size=shard_size, progress=False
            )
            best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    import ray

    from d2a_bench.executors import LocalExecutor
    from d2a_bench.executors.ray_cluster import RayExecutor

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=48)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    parser.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--shard-sizes", type=int, nargs="*", default=[1, 2, 4, 8, 16])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    n = args.episodes
    rows: list[tuple[str, int, str, float, float | None]] = []
    below: dict[int, int | None] = {}
    startup: dict[int, float] = {}
    for workers in args.workers:
        local = _timed(args.env, n, LocalExecutor(workers), 1, args.repeats)
        rows.append(("local pool", workers, "1", local, None))
        start = time.perf_counter()
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        startup[workers] = time.perf_counter() - start
        executor = RayExecutor(workers)  # uses the instance just started
        below[workers] = None
        for size in args.shard_sizes:
            wall = _timed(args.env, n, executor, size, args.repeats)
            overhead = wall / local - 1
            rows.append(("ray", workers, str(size), wall, overhead))
            if overhead < THRESHOLD and below[workers] is None:
                below[workers] = size
        ray.shutdown()
        print(f"done: {workers} worker(s)", flush=True)

    print(f"\ngenerate {args.env}: {n} episodes (seeds 0..{n - 1}), fastest of {args.repeats} run(s) each")
    print("| executor | workers | shard size | wall [s] | episodes/min | overhead vs local pool |")
    print("|---|---|---|---|---|---|")
    for name, workers, size, wall, overhead in rows:
        shown = "" if overhead is None else f"{100 * overhead:+.1f} %"
        print(f"| {name} | {workers} | {size} | {wall:.1f} | {60 * n / wall:.1f} | {shown} |")
    print()
    for workers in args.workers:
        size = below[workers]
        found = f"shard size {size}" if size is not None else f"none of {args.shard_sizes}"
        print(
            f"- {workers} worker(s): overhead below {100 * THRESHOLD:.0f} % from {found}; "
            f"starting the Ray instance took {startup[workers]:.1f} s (once per cluster, not in the rates)"
        )


if __name__ == "__main__":
    main()

"""``d2a-bench generate`` throughput with 1 and 2 worker processes.

python benchmarks/bench_generate.py [--episodes 200] [--env D2A-PickPlace-v0]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def main() -> None:
    from d2a_bench.dataset.generate import generate_dataset

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    parser.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    args = parser.parse_args()
    rows = []
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            manifest = generate_dataset(args.env, args.episodes, 0, Path(tmp) / "ds", workers=workers)
            wall = time.perf_counter() - start
        rows.append((workers, wall, manifest["n_success"]))
    base = rows[0][1]
    print(f"\ngenerate {args.env}, {args.episodes} episodes (seeds 0..{args.episodes - 1})")
    print("| workers | wall [s] | episodes/min | speed-up | expert successes |")
    print("|---|---|---|---|---|")
    for workers, wall, ok in rows:
        print(f"| {workers} | {wall:.1f} | {60 * args.episodes / wall:.1f} | {base / wall:.2f}x | {ok} |")


if __name__ == "__main__":
    main()

"""Minari export: time per episode and size on disk against the d2a-bench dataset it comes from.

python benchmarks/bench_minari_export.py [--episodes 100] [--work DIR]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def folder_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--work", help="folder for the data (default: a temporary one)")
    args = parser.parse_args()

    from d2a_bench.cli import main as cli
    from d2a_bench.dataset.minari_export import check_minari_dataset, export_minari

    work = Path(args.work or tempfile.mkdtemp(prefix="d2a_minari_"))
    data = work / "dataset"
    if not data.is_dir():
        cli(
            [
                "generate",
                "--episodes",
                str(args.episodes),
                "--seed",
                "0",
                "--out",
                str(data),
                "--workers",
                "2",
            ]
        )
    done = export_minari(data, "d2a/pickplace/bench-v0", work / "minari", progress=False, overwrite=True)
    start = time.monotonic()
    bad = check_minari_dataset("d2a/pickplace/bench-v0")
    check_s = time.monotonic() - start
    ours = folder_bytes(data)
    print()
    print(f"| {done.episodes} episodes of D2A-PickPlace-v0 | value |")
    print("|---|---|")
    print(f"| export, per episode (replay + write) | {done.seconds / done.episodes:.3f} s |")
    print(f"| replay check in the recovered env, per episode | {check_s / done.episodes:.3f} s |")
    print(f"| d2a-bench dataset on disk (H.264 RGB, lossless depth in mm, masks) | {ours / 1e6:.1f} MB |")
    print(
        f"| Minari dataset on disk (HDF5: JPEG RGB, float32 depth, infos) | {done.size_bytes / 1e6:.1f} MB |"
    )
    print(f"| ratio | {done.size_bytes / ours:.1f}x |")
    print(f"| episodes whose replayed success differs | {len(bad)} |")


if __name__ == "__main__":
    main()

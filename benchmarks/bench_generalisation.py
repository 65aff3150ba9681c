"""Is a trained generator short of data? Its validation figures on episodes it trained on against
held-out ones, the same count of each, sampled and replayed alike.

A generator that replays its training episodes far better than held-out ones has memorised
them, and more data would help it; one that does both alike is limited by its steps or its
capacity instead. Issue 47 reads ``full``'s 2000-episode run this way, beside its learning
curve, to say whether the data size was enough.

    python benchmarks/bench_generalisation.py --checkpoint checkpoints/work/i47/full.pt \\
        --train data/mix2000 --val data/mixval100 --cases 40
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def main() -> None:
    import torch

    from d2a_bench.generator.data import load_videos
    from d2a_bench.generator.factory import load_generator
    from d2a_bench.generator.validation import validate

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True, help="a generator checkpoint (or shipped name)")
    parser.add_argument("--train", required=True, help="the dataset it trained on (its first episodes)")
    parser.add_argument("--val", required=True, help="held-out episodes")
    parser.add_argument("--cases", type=int, default=40, help="episodes of each (default 40)")
    args = parser.parse_args()
    if args.cases < 1:
        parser.error(f"--cases must be at least 1, not {args.cases}")

    pipe = load_generator(args.checkpoint)
    print("| episodes | cases | replay success | trajectory L1 [px] | joint MAE [rad] | pixel L1 | CPU [s] |")
    print("|---|---|---|---|---|---|---|")
    for label, root in (("trained on", args.train), ("held out", args.val)):
        data = load_videos(Path(root), pipe.config, limit=args.cases)
        start = time.process_time()
        with tempfile.TemporaryDirectory() as pictures, torch.no_grad():
            got = validate(pipe, data, Path(pictures), 0)
        print(
            f"| {label} ({root}) | {len(data)} | {100 * got['val_success']:.1f} % | "
            f"{got['val_traj_l1_px']:.2f} | {got['val_policy_joint_mae_rad']:.4f} | "
            f"{got['val_pixel_l1']:.4f} | {time.process_time() - start:.0f} |",
            flush=True,
        )
    print(f"\nCPU: {torch.backends.cpu.get_cpu_capability()}")


if __name__ == "__main__":
    main()

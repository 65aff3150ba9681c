"""Does the generator's frame autoencoder keep the object? Its round trip of held-out videos, tracked.

For each episode of a dataset (use validation episodes, e.g. ``data/val``): every RGB frame
through the autoencoder of a generator checkpoint (frame 0 kept, as every method is given it),
then the evaluator's pixel-only tracker on the round trip and on the original video. Prints the
tracker's found rate and trajectory L1 for both (the evaluator's ``trajectory_l1_px`` against the
case's trajectory), the mean absolute colour error on the object's pixels (0-255) and the
decode's CPU time a video. A
generator's videos go through this decoder, so its found rate and trajectory error are a
ceiling for the generator's (``d2a-bench evaluate --method oracle --method-option
degrade=autoencoder`` scores the same round trip through the whole evaluation).

    python benchmarks/bench_autoencoder_objects.py --generator full|PATH [--data data/val]
        [--episodes 32] [--threads 1]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generator", action="append", required=True, help="variant name or checkpoint")
    parser.add_argument("--data", type=Path, default=Path("data/val"))
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()

    import torch

    from d2a_bench.generator.data import load_videos
    from d2a_bench.generator.factory import load_generator
    from d2a_bench.metrics.scores import trajectory_l1_px
    from d2a_bench.metrics.tracker import track_object

    torch.set_num_threads(args.threads)
    print(f"{args.data}, {args.threads} thread(s), CPU capability {torch.backends.cpu.get_cpu_capability()}")
    print(
        "| generator | decoder | found (round trip / original) | trajectory L1 [px] (round trip / original) "
        "| object colour error [0-255] | decode CPU a video [s] |"
    )
    print("|---|---|---|---|---|---|")
    for name in args.generator:
        pipe = load_generator(name, dtype="float32")
        ae = pipe.autoencoder
        data = load_videos(args.data, pipe.config, limit=args.episodes)
        found, truth_found, l1, truth_l1, colour, decode_s = [], [], [], [], [], 0.0
        for e in range(len(data)):
            video, mask = data.rgb[e], data.mask[e]
            frames = torch.from_numpy(video).permute(0, 3, 1, 2).float() / 255
            with torch.no_grad():
                z = ae.encode(frames).contiguous(memory_format=torch.channels_last)
                start = time.process_time()
                out = ae.decode(z).clamp(0, 1)
                decode_s += time.process_time() - start
            trip = (out.permute(0, 2, 3, 1).numpy() * 255 + 0.5).astype(np.uint8)
            trip[0] = video[0]
            for clip, f_out, l_out in ((trip, found, l1), (video, truth_found, truth_l1)):
                track = track_object(clip, mask[0])
                f_out.append(track.found.mean())
                l_out.append(trajectory_l1_px(data.cases[e].trajectory, track.points))
            on = mask[1:]
            colour.append(np.abs(video[1:][on].astype(float) - trip[1:][on].astype(float)).mean())
        print(
            f"| {name} | {pipe.config.autoencoder.decoder} "
            f"| {np.mean(found):.3f} / {np.mean(truth_found):.3f} "
            f"| {np.mean(l1):.2f} / {np.mean(truth_l1):.2f} | {np.mean(colour):.1f} "
            f"| {decode_s / len(data):.3f} |"
        )


if __name__ == "__main__":
    main()

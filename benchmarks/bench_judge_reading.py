"""How a judge reads a whole video: one pass, or windows of the training clip length.

For each judge (``--policy``, repeatable) and each reading (``one-pass``, or ``W/S``: windows of
W frames starting every S frames, the last one ending with the video, outputs averaged where
they overlap; ``MultimodalPolicy.forward_windows``), the mean absolute error per joint [rad] of
the judge's estimates against the demonstration, on the held-out episodes of a dataset from
``d2a-bench generate`` (their ground-truth videos, as ``train-policy`` validates). Printed as a
Markdown table; no replay (``bench_judge.py`` replays).

    python benchmarks/bench_judge_reading.py --data data/val --episodes 40 \\
        --policy rgb --policy rgbd --reading one-pass,8/8,16/16,8/4,8/2
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="a held-out dataset (never trained on)")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--policy", action="append", help="rgbd, rgb or a checkpoint (repeatable)")
    parser.add_argument("--reading", default="one-pass,8/8,16/16,8/4,8/2")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()

    import numpy as np
    import torch

    from d2a_bench.config import DepthConfig
    from d2a_bench.policy.data import load_episodes
    from d2a_bench.policy.inference import load_policy

    torch.set_num_threads(args.threads)
    readings: list[tuple[str, int, int | None]] = []
    for text in args.reading.split(","):
        if text == "one-pass":
            readings.append((text, 0, None))
        else:
            window, stride = (int(v) for v in text.split("/"))
            readings.append((text, window, stride))
    print(f"CPU {torch.backends.cpu.get_cpu_capability()}; {args.episodes} episodes of {args.data}\n")
    joints = " | ".join(f"q{k}" for k in range(1, 8))
    print(f"| judge | reading | {joints} | q1-6 mean | CPU-s a video |")
    print("|---|---|" + "---|" * 9)
    for name in args.policy or ["rgbd", "rgb"]:
        model = load_policy(name)
        cfg = model.config
        data = load_episodes(
            Path(args.data),
            DepthConfig(cfg.depth_near_m, cfg.depth_far_m),
            limit=args.episodes,
            size=cfg.autoencoder.image_size,
        )
        for label, window, stride in readings:
            errors, start = [], time.process_time()
            for e in range(data.rgb.shape[0]):
                rgb = torch.from_numpy(data.rgb[e : e + 1]).permute(0, 1, 4, 2, 3).float() / 255.0
                depth = torch.from_numpy(data.depth[e : e + 1].astype(np.float32))[:, :, None]
                with torch.no_grad():
                    out = model.forward_windows(rgb, depth if cfg.uses_depth else None, window, stride)
                joints = model.joints(out)[0].double().numpy()
                errors.append(np.abs(joints - data.joints[e]).mean(axis=0))
            cpu = (time.process_time() - start) / data.rgb.shape[0]
            mean = np.mean(errors, axis=0)
            cells = " | ".join(f"{v:.4f}" for v in mean)
            print(f"| {name} | {label} | {cells} | {mean[:6].mean():.4f} | {cpu:.2f} |")


if __name__ == "__main__":
    main()

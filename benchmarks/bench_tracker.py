"""The evaluator's pixel-only tracker against the true object path, on ground-truth renders.

The tracker sees only the video and the first-frame mask; its output is
compared with the episode's ground-truth trajectory (the object's mask centre
in every frame, as the simulator knows it). Seeds are the standard suite's.

    python benchmarks/bench_tracker.py [--episodes 100] [--seed 2000000] [--env D2A-PickPlace-v0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=2_000_000)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    args = parser.parse_args()

    import d2a_bench
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.metrics.scores import trajectory_l1_px
    from d2a_bench.metrics.tracker import track_object
    from d2a_bench.rollout import record_episode
    from d2a_bench.video import read_mp4, write_mp4

    env = d2a_bench.make_env(args.env)
    expert = PickPlaceExpert(env)
    per_episode, per_frame, found, seconds = [], [], [], []
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "v.mp4"
        for seed in range(args.seed, args.seed + args.episodes):
            ep = record_episode(env, seed, expert)
            write_mp4(path, ep.rgb, ep.fps)  # as the evaluator sees every video
            video = read_mp4(path)
            start = time.perf_counter()
            track = track_object(video, ep.mask[0])
            seconds.append(time.perf_counter() - start)
            per_episode.append(trajectory_l1_px(ep.trajectory, track.points))
            per_frame.extend(np.abs(track.points - ep.trajectory[:, :2]).sum(axis=1))
            found.append(track.found.mean())
    width = env.unwrapped.config.camera.width
    e, f = np.array(per_episode), np.array(per_frame)
    print(f"tracker vs true object path, {args.env}, {args.episodes} seeds from {args.seed} (H.264 video)\n")
    print("| figure | value |\n|---|---|")
    print(f"| mean L1 [px] | {e.mean():.3f} |")
    print(f"| mean L1 / width | {e.mean() / width:.5f} |")
    print(f"| median episode L1 [px] | {np.median(e):.3f} |")
    print(f"| p95 frame L1 [px] | {np.quantile(f, 0.95):.2f} |")
    print(f"| worst episode L1 [px] | {e.max():.2f} (seed {args.seed + int(e.argmax())}) |")
    print(f"| frames where the object was found | {100 * np.mean(found):.1f} % |")
    print(f"| time per 49-frame video | {1000 * np.median(seconds):.0f} ms |")


if __name__ == "__main__":
    main()

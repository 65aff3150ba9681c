"""The generator on held-out cases: sampling time, and what the policy and the tracker read from it.

For each seed: the case from the seeded env, a video from the generator, the
shipped policy's joint reading against the expert's joints (joints 1-6, the
ones replay is sensitive to), the replay's success (the evaluator's replay of
what the policy read, without its H.264 round trip), the tracker's trajectory
error and pixel L1 against the ground-truth render. ``d2a-bench evaluate
--method ours`` gives the benchmark's figures; this script isolates the generator
(use validation seeds, e.g. ``--seed 500000``, to compare sampler settings).

    python benchmarks/bench_generator.py [--generator full|PATH] [--episodes 20] [--seed 2000000]
        [--steps N] [--threads 2] [--dtype auto|float32|bfloat16] [--picture docs/generator_samples.png]

``--picture`` writes, for the first four cases, the reference image and generated RGB
frames, the generated depth below them, and the ground-truth render under that.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generator", default="full", help="shipped variant name or checkpoint path")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=2_000_000)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    parser.add_argument("--steps", type=int, help="sampler steps (default: the checkpoint's)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--dtype", default="auto", help="the denoiser's dtype (d2a_bench.precision)")
    parser.add_argument("--picture", help="write sample strips of the first 4 cases to this PNG")
    args = parser.parse_args()

    from dataclasses import replace

    import d2a_bench
    from d2a_bench.conditioning.case import case_from_episode
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.generator.factory import load_generator
    from d2a_bench.generator.validation import sample_strip
    from d2a_bench.metrics.scores import trajectory_l1_px
    from d2a_bench.metrics.tracker import track_object
    from d2a_bench.policy.inference import load_policy, predict
    from d2a_bench.replay import EVALUATOR_REPLAY, replay
    from d2a_bench.rollout import record_episode

    pipe = load_generator(args.generator, threads=args.threads, dtype=args.dtype)
    if args.steps:
        pipe.config = replace(pipe.config, sample_steps=args.steps)
    policy = load_policy("rgbd" if pipe.config.spec.depth else "rgb")
    env = d2a_bench.make_env(args.env)
    expert = PickPlaceExpert(env)
    seconds, joint, traj, l1, wins, strips = [], [], [], [], [], []
    for i, seed in enumerate(range(args.seed, args.seed + args.episodes)):
        ep = record_episode(env, seed, expert)
        case = case_from_episode(ep, f"case_{i:04d}")[0]
        start = time.perf_counter()
        video = pipe.generate(case, seed=i)
        seconds.append(time.perf_counter() - start)
        read = predict(policy, video.rgb, video.depth_m)
        joint.append(np.abs(read.joints[:, :6] - ep.joints[:, :6]).mean())
        wins.append(replay(env, seed, read.joints, read.gripper, EVALUATOR_REPLAY).success)
        traj.append(trajectory_l1_px(ep.trajectory, track_object(video.rgb, case.mask).points))
        l1.append(np.abs(video.rgb.astype(np.float32) - ep.rgb).mean() / 255.0)
        if args.picture and i < 4:
            cfg = pipe.config
            rel = (
                None
                if video.depth_m is None
                else (video.depth_m - cfg.depth_near_m) / (cfg.depth_far_m - cfg.depth_near_m)
            )
            strips.append(sample_strip(case.references[cfg.spec.reference], video.rgb, rel, ep.rgb))
    if strips:
        from pathlib import Path

        from PIL import Image

        Path(args.picture).parent.mkdir(parents=True, exist_ok=True)
        gap = np.full((6, strips[0].shape[1], 3), 255, np.uint8)
        Image.fromarray(np.concatenate([x for s in strips for x in (s, gap)][:-1])).save(args.picture)
    cfg = pipe.config
    print(
        f"generator {args.generator} ({cfg.spec.label}, {cfg.sample_steps} sampler steps), {args.env}, "
        f"{args.episodes} seeds from {args.seed}, {args.threads} threads, denoiser in "
        f"{pipe.precision.describe()}\n"
    )
    print("| figure | value |\n|---|---|")
    print(f"| sampling + decoding per case (median) | {np.median(seconds):.2f} s |")
    print(f"| policy joint MAE on the samples, joints 1-6 | {np.mean(joint):.4f} rad |")
    print(f"| replay success (the evaluator's replay) | {sum(wins)}/{len(wins)} |")
    print(f"| tracker trajectory L1 | {np.mean(traj):.2f} px |")
    print(f"| pixel L1 against the ground-truth render | {np.mean(l1):.4f} |")


if __name__ == "__main__":
    main()

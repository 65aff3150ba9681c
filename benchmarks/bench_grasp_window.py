"""Where two generators' videos differ for the judge: its joint error over the whole video and
around the grasp, on the cases one run wins and the other loses.

Two ``results.json`` of ``d2a-bench evaluate --method ours`` on the same cases split the seeds
into only-A, only-B and (the first ``--both`` of) both-succeeded. For each seed the script
records the expert's episode, generates a video with each generator (no H.264 round trip),
reads it with the shipped RGB-D judge and compares with the demonstration: the mean absolute
error of joints 1-6 over the video and in the frames around the grasp (``--before`` frames
before the demonstration first commands the gripper closed to ``--after`` after), and how many
frames the judge's gripper closing lags the demonstration's.

    python benchmarks/bench_grasp_window.py --generator-a full --results-a RUN_A/results.json \\
        --generator-b D.release.pt --steps-b 1 --results-b RUN_B/results.json [--both 10]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for side in ("a", "b"):
        parser.add_argument(f"--generator-{side}", required=True, help="shipped variant name or checkpoint")
        parser.add_argument(f"--steps-{side}", type=int, help="sampler passes (default the checkpoint's)")
        parser.add_argument(f"--results-{side}", type=Path, required=True, help="its results.json")
    parser.add_argument("--both", type=int, default=10, help="seeds both won, as a baseline (first N)")
    parser.add_argument("--before", type=int, default=4)
    parser.add_argument("--after", type=int, default=2)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    args = parser.parse_args()

    from dataclasses import replace

    import torch

    import d2a_bench
    from d2a_bench.allocator import keep_freed_memory
    from d2a_bench.conditioning.case import case_from_episode
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.generator.factory import load_generator
    from d2a_bench.policy.inference import load_policy, predict
    from d2a_bench.rollout import record_episode

    keep_freed_memory()
    torch.set_num_threads(1)
    won = [
        {c["seed"]: bool(c["success"]) for c in json.loads(p.read_text())["cases"]}
        for p in (args.results_a, args.results_b)
    ]
    seeds = sorted(set(won[0]) & set(won[1]))
    groups = {
        "only A": [s for s in seeds if won[0][s] and not won[1][s]],
        "only B": [s for s in seeds if won[1][s] and not won[0][s]],
        "both": [s for s in seeds if won[0][s] and won[1][s]][: args.both],
    }
    pipes = []
    for name, steps in ((args.generator_a, args.steps_a), (args.generator_b, args.steps_b)):
        pipe = load_generator(name)
        if steps:
            pipe.config = replace(pipe.config, sample_steps=steps)
        pipes.append(pipe)
    judge = load_policy("rgbd")
    env = d2a_bench.make_env(args.env)
    expert = PickPlaceExpert(env)
    print(
        "| cases | seeds | generator | joints 1-6, whole video [rad] | around the grasp [rad] "
        "| gripper lag [frames] |"
    )
    print("|---|---|---|---|---|---|")
    for group, members in groups.items():
        figures: list[list[tuple[float, float, int]]] = [[], []]
        for seed in members:
            episode = record_episode(env, seed, expert)
            case, _ = case_from_episode(episode, "case")
            grasp = int(np.argmax(episode.gripper > 0.5))
            window = slice(max(grasp - args.before, 0), grasp + args.after + 1)
            for k, pipe in enumerate(pipes):
                video = pipe.generate(case)
                read = predict(judge, video.rgb, video.depth_m)
                err = np.abs(read.joints[:, :6] - episode.joints[:, :6])
                closes = read.gripper > 0.6
                lag = int(np.argmax(closes)) - grasp if closes.any() else len(closes)
                figures[k].append((float(err.mean()), float(err[window].mean()), lag))
        for k, name in enumerate(("A", "B")):
            f = np.array(figures[k]) if figures[k] else np.full((1, 3), np.nan)
            print(
                f"| {group} | {len(members)} | {name} | {f[:, 0].mean():.4f} | {f[:, 1].mean():.4f} "
                f"| {np.abs(f[:, 2]).mean():.2f} |"
            )
    env.close()


if __name__ == "__main__":
    main()

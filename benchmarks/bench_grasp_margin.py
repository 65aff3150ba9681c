"""How much joint error each shape's grasp survives: a dataset's expert joints replayed with a bias.

Each episode's recorded joints are replayed in its own scene with a per-episode joint bias drawn
from N(0, sigma) on joints 1-6 and N(0, wrist-factor x sigma) on the wrist (the judges read the
wrist about five times less precisely), ``--replays`` draws an episode, and the successes are
counted per object shape: a shape whose grasp fails under a judge-sized error makes an
instrument that fails ground truth (docs/suites.md, 'The hard level's camera and shapes').

    python benchmarks/bench_grasp_margin.py --data DATASET [--sigma 0 0.01] [--episodes 50]
        [--replays 2] [--wrist-factor 5] [--env ID]

``--env`` replays in another registered env with the same scenes (a dataset of an env YAML since
changed: register the YAML it was made with under another id, on ``D2A_ENVS_PATH``).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter, defaultdict
from pathlib import Path


def main() -> None:
    import numpy as np

    import d2a_bench
    from d2a_bench.dataset.reader import episode_folders, read_episode, read_manifest
    from d2a_bench.replay import EVALUATOR_REPLAY, replay

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, type=Path, help="a dataset from d2a-bench generate")
    parser.add_argument("--sigma", type=float, nargs="+", default=[0.0, 0.01], help="bias sigma [rad]")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--replays", type=int, default=2, help="bias draws per episode")
    parser.add_argument("--wrist-factor", type=float, default=5.0)
    parser.add_argument("--env", help="replay in this env id (default: the dataset's own)")
    args = parser.parse_args()
    env = d2a_bench.make_env(args.env or read_manifest(args.data)["env_id"])
    wins: dict[tuple[str, float], list[bool]] = defaultdict(list)
    reasons: dict[tuple[str, float], Counter[str]] = defaultdict(Counter)
    for folder in episode_folders(args.data)[: args.episodes]:
        ep = read_episode(folder)
        shape = json.loads((folder / "episode.json").read_text())["object"]["shape"]
        for sigma in args.sigma:
            for draw in range(args.replays):
                rng = np.random.default_rng([ep.seed, draw])
                bias = rng.normal(0.0, sigma, 7)
                bias[6] *= args.wrist_factor
                out = replay(env, ep.seed, ep.joints + bias, ep.gripper, EVALUATOR_REPLAY)
                wins[shape, sigma].append(out.success)
                if out.reason:
                    reasons[shape, sigma][out.reason] += 1
    print(f"\n{args.data}: expert joints replayed with a per-episode bias (wrist x{args.wrist_factor:g})")
    print("| shape | sigma [rad] | successes | failures |")
    print("|---|---|---|---|")
    for shape, sigma in sorted(wins):
        won = wins[shape, sigma]
        why = ", ".join(f"{r} {n}" for r, n in reasons[shape, sigma].most_common()) or "none"
        print(f"| {shape} | {sigma:g} | {sum(won)}/{len(won)} | {why} |")


if __name__ == "__main__":
    main()

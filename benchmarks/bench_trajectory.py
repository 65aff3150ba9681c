"""Mask-centre trajectories against the object's projected 3-D centre.

The paper's trajectory is the centre of the object's mask; the simulator knows
the object's true centre. Their distance in pixels, per frame, over N seeds.
Target (issue 3): within 1.5 px at 128x128 over 50 seeds.

    python benchmarks/bench_trajectory.py [--episodes 50] [--seed 0] [--env D2A-PickPlace-v0]
"""

from __future__ import annotations

import argparse

import numpy as np


def errors(env_id: str, episodes: int, seed: int) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Per-frame pixel distances, the frames' visibility, and the expert phase of each frame."""
    import d2a_bench
    from d2a_bench.camera import project
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.rollout import record_episode

    env = d2a_bench.make_env(env_id)
    expert = PickPlaceExpert(env)
    base = env.unwrapped
    errs, visible, phases = [], [], []
    for s in range(seed, seed + episodes):
        ep = record_episode(env, s, expert)
        centre_px, _ = project(ep.object_pose[:, :3], base.intrinsics, base.T_world_cam)
        errs.append(np.linalg.norm(ep.trajectory[:, :2] - centre_px, axis=1))
        visible.append(ep.trajectory_visible)
        phases.extend(["start", *ep.phases])
    env.close()
    return np.concatenate(errs), np.concatenate(visible), phases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    args = parser.parse_args()
    err, vis, phases = errors(args.env, args.episodes, args.seed)
    last = args.seed + args.episodes - 1
    print(f"\nMask centre vs projected 3-D centre, {args.env}, seeds {args.seed}..{last}")
    print("| frames | n | mean [px] | median [px] | p95 [px] | max [px] |")
    print("|---|---|---|---|---|---|")
    groups = {"all": np.ones_like(vis), "object visible": vis}
    for phase in dict.fromkeys(phases):
        groups[f"phase {phase}"] = np.array([p == phase for p in phases])
    for name, sel in groups.items():
        e = err[sel]
        stats = f"{e.mean():.2f} | {np.median(e):.2f} | {np.percentile(e, 95):.2f} | {e.max():.2f}"
        print(f"| {name} | {e.size} | {stats} |")


if __name__ == "__main__":
    main()

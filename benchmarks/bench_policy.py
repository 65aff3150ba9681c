"""The policy as a judge: joint error on held-out episodes, and oracle success.

- Joint-angle mean absolute error [rad] and gripper-state accuracy on the
  episodes of a held-out dataset (never trained on).
- Oracle success: the ground-truth render of the expert's episode (through the
  same H.264 encoding a dataset uses) -> policy -> replay, on held-out seeds,
  with failure reasons counted.
- Inference time per 49-frame episode on this CPU.

    python benchmarks/bench_policy.py --policy CKPT [--val DIR] [--seeds 100] [--seed 2000000]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np


def joint_figures(policy_path: Path, val_dir: Path) -> dict[str, float]:
    from d2a_bench.config import DepthConfig
    from d2a_bench.policy.data import load_episodes
    from d2a_bench.policy.inference import load_policy
    from d2a_bench.policy.training import evaluate

    model = load_policy(policy_path)
    cfg = model.config
    data = load_episodes(val_dir, DepthConfig(cfg.depth_near_m, cfg.depth_far_m))
    return {**evaluate(model, data), "episodes": data.rgb.shape[0]}


def oracle(policy_path: Path, seeds: list[int], smoothing: int) -> dict[str, object]:
    import d2a_bench
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.policy.inference import load_policy, predict
    from d2a_bench.replay import ReplayConfig, replay
    from d2a_bench.rollout import record_episode
    from d2a_bench.video import read_mp4, write_mp4

    model = load_policy(policy_path)
    env, judge = d2a_bench.make_env("D2A-PickPlace-v0"), d2a_bench.make_env("D2A-PickPlace-v0")
    expert = PickPlaceExpert(env)
    reasons: Counter[str] = Counter()
    times, wins = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        video = Path(tmp) / "v.mp4"
        for seed in seeds:
            ep = record_episode(env, seed, expert)
            write_mp4(video, ep.rgb, ep.fps)
            rgb = read_mp4(video)
            start = time.perf_counter()
            pred = predict(model, rgb, ep.depth_m)
            times.append(time.perf_counter() - start)
            out = replay(judge, seed, pred.joints, pred.gripper, ReplayConfig(smoothing_frames=smoothing))
            wins += out.success
            reasons[out.reason or "success"] += 1
    return {"success": wins, "n": len(seeds), "reasons": dict(reasons), "infer_s": float(np.median(times))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", type=Path, required=True)
    parser.add_argument("--val", type=Path)
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument(
        "--seed", type=int, default=2_000_000, help="first oracle seed (default: the standard suite)"
    )
    parser.add_argument("--smoothing", type=int, default=3)
    args = parser.parse_args()
    if args.val:
        j = joint_figures(args.policy, args.val)
        print(
            f"\nHeld-out episodes ({int(j['episodes'])}): joint MAE {j['joint_mae_rad']:.4f} rad, "
            f"gripper accuracy {j['gripper_acc']:.3f}"
        )
        print("| joint | " + " | ".join(str(k) for k in range(1, 8)) + " |")
        print("|---|" + "---|" * 7)
        print("| MAE [rad] | " + " | ".join(f"{j[f'joint{k}_mae_rad']:.4f}" for k in range(1, 8)) + " |")
    if args.seeds:
        o = oracle(args.policy, list(range(args.seed, args.seed + args.seeds)), args.smoothing)
        last = args.seed + args.seeds - 1
        print(
            f"\nOracle (ground-truth video -> policy -> replay), seeds {args.seed}..{last}, "
            f"smoothing {args.smoothing}: {o['success']}/{o['n']} = {100 * o['success'] / o['n']:.1f} %"
        )
        print("| outcome | count |\n|---|---|")
        for k, v in sorted(o["reasons"].items(), key=lambda kv: -kv[1]):
            print(f"| {k} | {v} |")
        print(f"\nInference time per episode (median): {1e3 * o['infer_s']:.0f} ms")


if __name__ == "__main__":
    main()

"""Expert success rate over consecutive seeds of every registered env.

Target (issue 2): at least 98 % success over 200 consecutive seeds of each env,
and no joint target outside the Panda's limits.

    python benchmarks/bench_expert.py [--episodes 200] [--seed 0] [--workers 2] [--env ID ...]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time
from collections import Counter

import numpy as np

_state: dict = {}


def _init(env_id: str) -> None:
    import d2a_bench
    from d2a_bench.experts import PickPlaceExpert

    env = d2a_bench.make_env(env_id)
    _state.update(env=env, expert=PickPlaceExpert(env))


def _run(seed: int) -> dict:
    from d2a_bench.experts.pick_place import PickPlaceExpert

    env = _state["env"]
    expert: PickPlaceExpert = _state["expert"]
    base = env.unwrapped
    env.reset(seed=seed)
    expert.reset()
    low, high = base.ids.arm_range[:, 0], base.ids.arm_range[:, 1]
    worst = 0.0
    grasped_once = False
    info: dict = {}
    for _ in range(base.config.episode.frames - 1):
        action = expert.act()
        worst = max(worst, float(np.max(np.r_[low - action[:7], action[:7] - high])))
        _, _, terminated, _, info = env.step(action)
        grasped_once |= info["is_grasped"]
        if terminated:
            break
    reason = "ok"
    if not info["success"]:
        if info["sim_diverged"]:
            reason = "sim diverged"
        elif not grasped_once:
            reason = "never grasped"
        elif info["max_lift_m"] < base.config.success.min_lift_m:
            reason = "not lifted"
        elif -info["reward_terms"]["place"] > base.config.success.position_tolerance_m:
            reason = "placed off target"
        else:
            reason = "not resting / still held"
    return {
        "seed": seed,
        "success": bool(info["success"]),
        "reason": reason,
        "limit_excess": worst,
        "shape": base.layout.object.shape,
    }


def bench(env_id: str, episodes: int, seed: int, workers: int) -> dict:
    start = time.perf_counter()
    seeds = list(range(seed, seed + episodes))
    if workers > 1:
        with mp.get_context("spawn").Pool(workers, _init, (env_id,)) as pool:
            rows = pool.map(_run, seeds, chunksize=4)
    else:
        _init(env_id)
        rows = [_run(s) for s in seeds]
    wall = time.perf_counter() - start
    ok = sum(r["success"] for r in rows)
    return {
        "env": env_id,
        "episodes": episodes,
        "success": ok,
        "rate": ok / episodes,
        "reasons": Counter(r["reason"] for r in rows if not r["success"]),
        "failed_seeds": [r["seed"] for r in rows if not r["success"]],
        "failed_shapes": Counter(r["shape"] for r in rows if not r["success"]),
        "limit_excess": max(r["limit_excess"] for r in rows),
        "wall_s": wall,
    }


def main() -> None:
    import d2a_bench

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--env", nargs="*", default=None)
    args = parser.parse_args()
    results = [
        bench(e, args.episodes, args.seed, args.workers) for e in (args.env or d2a_bench.known_env_ids())
    ]
    print(f"\nExpert success, seeds {args.seed}..{args.seed + args.episodes - 1}, {args.workers} workers")
    print("| env | episodes | success | rate | max joint-limit excess [rad] | failures | wall [s] |")
    print("|---|---|---|---|---|---|---|")
    for r in results:
        fails = ", ".join(f"{k}: {v}" for k, v in r["reasons"].items()) or "-"
        print(
            f"| {r['env']} | {r['episodes']} | {r['success']} | {100 * r['rate']:.1f} % | "
            f"{max(r['limit_excess'], 0.0):.4f} | {fails} | {r['wall_s']:.0f} |"
        )
    for r in results:
        if r["failed_seeds"]:
            print(f"{r['env']}: failed seeds {r['failed_seeds']} (shapes {dict(r['failed_shapes'])})")


if __name__ == "__main__":
    main()

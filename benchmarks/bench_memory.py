"""Resident memory over a long run: 1000+ frames recorded in one env, and 30 env make/close cycles.

A renderer leak shows as RSS that keeps growing; a flat line passes.

    python benchmarks/bench_memory.py [--frames 1000]
"""

from __future__ import annotations

import argparse
import gc
import resource


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def main() -> None:
    import d2a_bench
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.rollout import record_episode

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--env", default="D2A-PickPlace-v0")
    args = parser.parse_args()

    env = d2a_bench.make_env(args.env)
    expert = PickPlaceExpert(env)
    frames, seed, samples = 0, 0, []
    while frames < args.frames:
        record_episode(env, seed, expert)  # steps, RGB-D and segmentation renders
        frames += env.unwrapped.config.episode.frames
        seed += 1
        samples.append((frames, _rss_mb()))
    env.close()
    cycles = []
    for _ in range(30):
        e = d2a_bench.make_env(args.env)
        e.reset(seed=0)
        e.close()
        del e
        gc.collect()
        cycles.append(_rss_mb())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"\nMemory, {args.env}: {frames} frames recorded in one env, then 30 make/reset/close cycles")
    print("| after | RSS [MB] |")
    print("|---|---|")
    shown = samples[:: max(1, len(samples) // 5)]
    if shown[-1] != samples[-1]:
        shown.append(samples[-1])
    for f, rss in shown:
        print(f"| {f} frames | {rss:.0f} |")
    for k in (0, 9, 19, 29):
        print(f"| make/reset/close cycle {k + 1} | {cycles[k]:.0f} |")
    growth = samples[-1][1] - samples[len(samples) // 5][1]
    print(
        f"\nRSS growth over the last 80 % of the run: {growth:+.1f} MB; "
        f"make/close cycles 11-30: RSS between {min(cycles[10:]):.0f} and {max(cycles[10:]):.0f} MB; "
        f"peak RSS {peak:.0f} MB"
    )


if __name__ == "__main__":
    main()

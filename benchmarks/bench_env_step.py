"""Env step speed with RGB-D observations against bare ``mujoco.Renderer`` rendering.

Everything runs on one core (process pinned to CPU 0, Mesa's llvmpipe limited to
one thread). For each env: the expert's actions of a few seeds are replayed
through ``env.step`` (IK is not timed), and, interleaved in the same run, the
same states are rendered with a bare ``mujoco.Renderer`` (RGB, then depth).

Target (issue 2): the env's overhead over bare rendering is at most 15 %.

    python benchmarks/bench_env_step.py [--env ID ...] [--episodes 4]
"""

from __future__ import annotations

import os

os.environ["LP_NUM_THREADS"] = "1"  # before Mesa loads
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import time

import mujoco
import numpy as np


def _expert_actions(env_id: str, seeds: list[int]) -> list[np.ndarray]:
    import d2a_bench
    from d2a_bench.experts import PickPlaceExpert

    env = d2a_bench.make_env(env_id)
    expert = PickPlaceExpert(env)
    plans = []
    for seed in seeds:
        env.reset(seed=seed)
        expert.reset()
        acts = []
        for _ in range(env.unwrapped.config.episode.frames - 1):
            a = expert.act()
            env.step(a)
            acts.append(a)
        plans.append(np.stack(acts))
    env.close()
    return plans


def bench(env_id: str, episodes: int, repeats: int) -> dict:
    import d2a_bench

    seeds = list(range(episodes))
    plans = _expert_actions(env_id, seeds)
    env = d2a_bench.make_env(env_id)
    base = env.unwrapped
    cfg = base.config
    bare = mujoco.Renderer(base.model, cfg.camera.height, cfg.camera.width)
    cam = base.ids.camera

    def run_env() -> tuple[float, int]:
        total, n = 0.0, 0
        for seed, acts in zip(seeds, plans, strict=True):
            env.reset(seed=seed)
            t = time.perf_counter()
            for a in acts:
                env.step(a)
            total += time.perf_counter() - t
            n += len(acts)
        return total, n

    def run_bare() -> tuple[float, int]:
        # The same states the env stepped through, rendered RGB then depth.
        total, n = 0.0, 0
        for seed, acts in zip(seeds, plans, strict=True):
            env.reset(seed=seed)
            for a in acts:
                env.step(a)
                t = time.perf_counter()
                bare.disable_depth_rendering()
                bare.update_scene(base.data, camera=cam)
                bare.render()
                bare.enable_depth_rendering()
                bare.update_scene(base.data, camera=cam)
                bare.render()
                total += time.perf_counter() - t
                n += 1
        return total, n

    def run_physics() -> tuple[float, int]:
        # env.step without rendering: the physics and bookkeeping share.
        renderer = base._camera()
        original = renderer.rgbd
        blank = original(base.data)
        renderer.rgbd = lambda data: blank  # type: ignore[method-assign]
        try:
            return run_env()
        finally:
            renderer.rgbd = original  # type: ignore[method-assign]

    run_env(), run_bare()  # warm up both GL contexts
    results: dict[str, list[float]] = {"env": [], "bare": [], "physics": []}
    for _ in range(repeats):
        for key, fn in (("env", run_env), ("bare", run_bare), ("physics", run_physics)):
            total, n = fn()
            results[key].append(total / n)
    bare.close()
    env.close()
    med = {k: float(np.median(v)) for k, v in results.items()}
    return {
        "env": env_id,
        "res": f"{cfg.camera.width}x{cfg.camera.height}",
        "arm": cfg.render.arm_geometry,
        "env_ms": med["env"] * 1e3,
        "bare_ms": med["bare"] * 1e3,
        "physics_ms": med["physics"] * 1e3,
        "overhead": med["env"] / med["bare"] - 1,
    }


def main() -> None:
    import d2a_bench

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", nargs="*", default=None)
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    os.sched_setaffinity(0, {0})
    rows = [bench(e, args.episodes, args.repeats) for e in (args.env or d2a_bench.known_env_ids())]
    print("\nEnv step (RGB + depth observation) vs bare mujoco.Renderer (RGB then depth), one core")
    print(
        "| env | resolution | arm meshes | env step [ms] | env fps | bare render [ms] | bare fps "
        "| env physics only [ms] | overhead over bare |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['env']} | {r['res']} | {r['arm']} | {r['env_ms']:.2f} | {1e3 / r['env_ms']:.0f} | "
            f"{r['bare_ms']:.2f} | {1e3 / r['bare_ms']:.0f} | {r['physics_ms']:.2f} | "
            f"{100 * r['overhead']:+.1f} % |"
        )


if __name__ == "__main__":
    main()

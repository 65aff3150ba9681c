"""The judges on ground-truth video, as rendered and made imperfect: success, and why they fail.

For each held-out seed the expert's episode is recorded once and its RGB passed through the
same H.264 encoding ``evaluate`` uses; then, for every degradation
(``d2a_bench.methods.degrade``) and every judge (``--policy``, repeatable): joints and gripper
regressed from the video, replayed in the scene (``EVALUATOR_REPLAY``), scored. Printed:

- success per degradation and judge, with Wilson intervals and failure reasons;
- per-joint mean absolute error [rad] on the undegraded videos, and the wrist's (joint 7) error
  beside its mod-pi error (the part the head's (cos 2q7, sin 2q7) cannot see);
- for each failure on undegraded video, the phase (``Episode.phases``) where the error is
  largest, which joint, and whether the replay succeeds with the true wrist, the true joints
  1-6, or the true gripper put back (``--diagnose``);
- the expert's own joints replayed, for reference.

    python benchmarks/bench_judge.py --policy rgbd --policy rgb --seed 3100000 --seeds 50 \\
        [--degrade none,autoencoder,blur,noise,hold] [--diagnose]

Held-out seeds outside every suite and dataset (default 3100000..) are for selection; the
closing figures use the ``standard`` suite (``--seed 2000000 --seeds 100``).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np


def _mod_pi(d: np.ndarray) -> np.ndarray:
    return np.abs((d + np.pi / 2) % np.pi - np.pi / 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", action="append", help="rgbd, rgb or a checkpoint (repeatable)")
    parser.add_argument("--seed", type=int, default=3_100_000)
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--degrade", default="none,autoencoder,blur,noise,hold")
    parser.add_argument("--diagnose", action="store_true")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    policies = args.policy or ["rgbd", "rgb"]

    import torch

    import d2a_bench
    from d2a_bench.experts import PickPlaceExpert
    from d2a_bench.methods.degrade import DEGRADATIONS, degrader
    from d2a_bench.metrics.scores import wilson_interval
    from d2a_bench.policy.inference import load_policy, predict
    from d2a_bench.replay import EVALUATOR_REPLAY, replay
    from d2a_bench.rollout import record_episode
    from d2a_bench.video import Video, read_mp4, write_mp4

    torch.set_num_threads(args.threads)
    kinds = args.degrade.split(",")
    degraders = {k: degrader(k) for k in kinds}
    models = {p: load_policy(p) for p in policies}
    env, judge = d2a_bench.make_env("D2A-PickPlace-v0"), d2a_bench.make_env("D2A-PickPlace-v0")
    expert = PickPlaceExpert(env)
    wins: dict[tuple[str, str], int] = Counter()
    reasons: dict[tuple[str, str], Counter[str]] = defaultdict(Counter)
    errors: dict[str, list[np.ndarray]] = defaultdict(list)
    wrist_mod_pi: dict[str, list[float]] = defaultdict(list)
    diagnoses: list[str] = []
    expert_wins = 0
    seeds = list(range(args.seed, args.seed + args.seeds))
    start = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        video_file = Path(tmp) / "v.mp4"
        for seed in seeds:
            ep = record_episode(env, seed, expert)
            write_mp4(video_file, ep.rgb, ep.fps)
            truth = Video(rgb=read_mp4(video_file), depth_m=ep.depth_m)
            expert_wins += replay(judge, seed, ep.joints, ep.gripper, EVALUATOR_REPLAY).success
            for kind in kinds:
                video = degraders[kind](truth)
                if kind != "none":  # a degraded video goes through the codec as a method's would
                    write_mp4(video_file, video.rgb, ep.fps)
                    video = Video(rgb=read_mp4(video_file), depth_m=video.depth_m)
                for name, model in models.items():
                    pred = predict(model, video.rgb, video.depth_m if model.config.uses_depth else None)
                    out = replay(judge, seed, pred.joints, pred.gripper, EVALUATOR_REPLAY)
                    wins[kind, name] += out.success
                    reasons[kind, name][out.reason or "success"] += 1
                    if kind != "none":
                        continue
                    err = np.abs(pred.joints - ep.joints)
                    errors[name].append(err.mean(0))
                    wrist_mod_pi[name].append(float(_mod_pi(pred.joints[:, 6] - ep.joints[:, 6]).mean()))
                    if args.diagnose and not out.success:
                        diagnoses.append(_diagnose(name, seed, ep, pred, out, judge))
    cpu_s = time.process_time() - start
    cap = torch.backends.cpu.get_cpu_capability()
    n = len(seeds)
    print(f"\nseeds {seeds[0]}..{seeds[-1]} ({n}); CPU {cap}; {cpu_s:.0f} s CPU in all")
    print(f"expert's own joints replayed: {expert_wins}/{n}\n")
    print("| video | " + " | ".join(policies) + " |")
    print("|---|" + "---|" * len(policies))
    for kind in kinds:
        cells = []
        for name in policies:
            k = wins[kind, name]
            lo, hi = wilson_interval(k, n)
            fails = ", ".join(f"{r} {c}" for r, c in reasons[kind, name].most_common() if r != "success")
            cells.append(f"{k}/{n} ({100 * lo:.1f}-{100 * hi:.1f})" + (f"; {fails}" if fails else ""))
        print(f"| {DEGRADATIONS[kind]} | " + " | ".join(cells) + " |")
    if errors:
        print("\nMean absolute joint error on the undegraded videos [rad]:\n")
        print("| judge | " + " | ".join(f"q{k}" for k in range(1, 8)) + " | q7 mod pi |")
        print("|---|" + "---|" * 8)
        for name in policies:
            e = np.mean(errors[name], axis=0)
            cells = " | ".join(f"{v:.4f}" for v in e)
            print(f"| {name} | {cells} | {np.mean(wrist_mod_pi[name]):.4f} |")
    for line in diagnoses:
        print(line)


def _diagnose(name: str, seed: int, ep: Any, pred: Any, out: Any, judge: Any) -> str:
    """Where a failed replay went wrong, and which correction saves it."""
    from d2a_bench.replay import EVALUATOR_REPLAY, replay

    err = np.abs(pred.joints - ep.joints)
    frame = int(err.max(1).argmax())
    joint = int(err[frame].argmax()) + 1
    phase = ep.phases[min(frame, len(ep.phases) - 1)] if frame else "start"
    fixes = {}
    for label, joints, grip in (
        ("true wrist", np.c_[pred.joints[:, :6], ep.joints[:, 6:]], pred.gripper),
        ("true q1-6", np.c_[ep.joints[:, :6], pred.joints[:, 6:]], pred.gripper),
        ("true gripper", pred.joints, ep.gripper),
    ):
        fixes[label] = replay(judge, seed, joints, grip, EVALUATOR_REPLAY).success
    closed_pred = np.flatnonzero(pred.gripper > 0.5)
    closed_true = np.flatnonzero(ep.gripper > 0.5)
    span = lambda c: f"{c[0]}-{c[-1]}" if len(c) else "never"  # noqa: E731
    saved = ", ".join(k for k, v in fixes.items() if v) or "none"
    return (
        f"- {name} seed {seed}: {out.reason}; largest error q{joint} {err[frame, joint - 1]:.3f} rad at "
        f"frame {frame} ({phase}); mean error q1-7 {np.array2string(err.mean(0), precision=3)}; "
        f"gripper closed {span(closed_pred)} (truth {span(closed_true)}); saved by: {saved}"
    )


if __name__ == "__main__":
    main()

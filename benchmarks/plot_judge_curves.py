"""Judges' learning curves from their checkpoints' logs: the held-out replay success
(``train-policy --val-replays``) and the joint error against process CPU minutes.

    python benchmarks/plot_judge_curves.py --policy rgbd --policy rgb --out docs/judge_curves.png

Prints the curves as a Markdown table too. CPU minutes are the training process's
(``time.process_time``), comparable only between runs on one kind of CPU (the card names it).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", action="append", required=True, help="rgbd, rgb or a checkpoint")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    args = parser.parse_args()

    from curve_figure import X_LABEL, finish, two_panels

    from d2a_bench.checkpoint_io import load_checkpoint
    from d2a_bench.policy.inference import resolve_policy

    fig, ax_s, ax_j = two_panels()
    print("| judge | step | CPU [min] | joints 1-6 MAE [rad] | wrist MAE [rad] | replayed |")
    print("|---|---|---|---|---|---|")
    for name in args.policy:
        ckpt = load_checkpoint(resolve_policy(name))
        vals = [e for e in ckpt["state"]["log"] if "joint_mae_rad" in e and e.get("cpu_s") is not None]
        if not vals:
            raise SystemExit(f"{name}: its log has no validation with CPU time")
        cpu = [e["cpu_s"] / 60 for e in vals]
        arm = [sum(e[f"joint{k}_mae_rad"] for k in range(1, 7)) / 6 for e in vals]
        label = f"{name} ({ckpt['policy_config']['variant']})"
        for e, c, a in zip(vals, cpu, arm, strict=True):
            replayed = f"{100 * e['val_success']:.0f} %" if "val_success" in e else "-"
            print(f"| {name} | {e['step']} | {c:.1f} | {a:.4f} | {e['joint7_mae_rad']:.4f} | {replayed} |")
        if all("val_success" in e for e in vals):
            ax_s.plot(cpu, [100 * e["val_success"] for e in vals], marker="o", label=label)
        ax_j.plot(cpu, arm, marker="o", label=label)
    ax_s.set(xlabel=X_LABEL, ylabel="held-out replays succeeding [%]", ylim=(0, 102))
    ax_j.set(xlabel=X_LABEL, ylabel="joints 1-6 mean abs. error [rad]", yscale="log")
    print()
    finish(fig, (ax_s, ax_j), args.out)


if __name__ == "__main__":
    main()

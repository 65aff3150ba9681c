"""Generators' learning curves from their checkpoints' logs, on one set of axes: the validation
cases' replay success and the judge's joint error against the training process's CPU minutes.

    python benchmarks/plot_generator_curves.py --generator full=shipped \
        --generator checkpoints/work/small.pt=new --out docs/generator_curves.png

``NAME=LABEL`` names a curve (default: the name). A recipe that trains its own frame
autoencoder (stage 1 of ``train-generator``) starts its curve at that stage's CPU time, when
the checkpoint recorded it; a recipe that reused one (``--autoencoder-from``) starts at 0, and
the table says so; ``--count-autoencoder NAME`` counts a reused stage's recorded CPU time too,
for a recipe whose autoencoder stage was trained once and shared. Each validation was scored by
the judge shipped when it ran: curves of runs from before a judge changed are not comparable
point for point (the legend gives each run's dates in the cards). Prints the curves as a
Markdown table too. CPU minutes are comparable only between runs on one kind of CPU (the cards
name theirs).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def autoencoder_cpu_s(state: dict[str, Any], count_reused: bool = False) -> float | None:
    """CPU seconds of the run's own autoencoder stage, None when it reused one (unless
    ``count_reused``: a stage trained for this recipe and reused from a sibling run) or did not
    record it."""
    ae = state.get("autoencoder", {})
    if "from" in ae and not count_reused:
        return None
    log = ae.get("log") or [{}]
    value = log[-1].get("cpu_s")
    return None if value is None else float(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generator", action="append", required=True, help="NAME[=LABEL]: variant or path")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    parser.add_argument(
        "--count-autoencoder",
        action="append",
        default=[],
        help="NAME: count the CPU time its checkpoint recorded for a reused autoencoder stage",
    )
    args = parser.parse_args()

    from curve_figure import X_LABEL, finish, two_panels

    from d2a_bench.generator.checkpoint import read_checkpoint, resolve_generator

    fig, ax_s, ax_j = two_panels()
    print("| generator | step | CPU [min] | replay success | joints 1-6 MAE [rad] | trajectory L1 [px] |")
    print("|---|---|---|---|---|---|")
    notes = []
    for spec in args.generator:
        name, _, label = spec.partition("=")
        ckpt = read_checkpoint(resolve_generator(name))
        state = ckpt["state"]
        vals = [e for e in state["log"] if "val_success" in e and e.get("cpu_s") is not None]
        if not vals:
            raise SystemExit(f"{name}: its log has no validation with CPU time")
        ae_s = autoencoder_cpu_s(state, count_reused=name in args.count_autoencoder)
        start = (ae_s or 0.0) / 60
        notes.append(
            f"{label or name}: "
            + (
                f"its autoencoder stage {start:.1f} CPU-min included"
                + (" (reused, trained for this recipe)" if "from" in state.get("autoencoder", {}) else "")
                if ae_s
                else "autoencoder reused, not counted"
            )
        )
        cpu = [start + e["cpu_s"] / 60 for e in vals]
        for e, c in zip(vals, cpu, strict=True):
            print(
                f"| {label or name} | {e['step']} | {c:.1f} | {100 * e['val_success']:.0f} % | "
                f"{e['val_policy_joint_mae_rad']:.4f} | {e['val_traj_l1_px']:.2f} |"
            )
        ax_s.plot(cpu, [100 * e["val_success"] for e in vals], marker="o", label=label or name)
        ax_j.plot(cpu, [e["val_policy_joint_mae_rad"] for e in vals], marker="o", label=label or name)
    print("\n" + "; ".join(notes))
    ax_s.set(xlabel=X_LABEL, ylabel="validation replays succeeding [%]", ylim=(0, 102))
    ax_j.set(xlabel=X_LABEL, ylabel="judge's joints 1-6 error [rad]", yscale="log")
    finish(fig, (ax_s, ax_j), args.out)


if __name__ == "__main__":
    main()

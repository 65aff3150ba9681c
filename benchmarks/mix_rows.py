"""Issue 47's rows: every conditioning scheme trained alike on ``D2A-PickPlace-Mix-v0`` and scored
on every suite, one row at a time, each step resumable.

What stays equal for every row: the training episodes, the autoencoder, the seed, the recipe and
the step count (:data:`RECIPE`, :data:`STEPS`); only ``--variant`` differs. A row is a variant
read by its judge (:data:`ROWS`): the four seed baselines generate RGB only and are read by the
RGB judge (the paper's protocol), ``full`` and Table 3's rows generate RGB + depth for the RGB-D
judge, and ``full-rgb-judge`` is ``full``'s weights and videos read by the RGB judge (the judge
swap that tells judge from conditioning).

    python benchmarks/mix_rows.py train V      # train-generator with the recipe; resumes
    python benchmarks/mix_rows.py score V      # evaluate on every suite; keeps results.json
    python benchmarks/mix_rows.py card V       # the row's model card and learning curve
    python benchmarks/mix_rows.py status       # what is trained and scored
    python benchmarks/mix_rows.py queue        # each row in turn: train, card, score (resumable)

``score`` keeps each suite's ``results.json`` as ``benchmarks/results/mix_rows/<suite>/<row>.json``
with the row's training record (``ablation``: steps, CPU minutes, the command), which
``benchmarks/suite_comparisons.py`` turns into the per-suite tables and verdicts. A suite already
kept is skipped, so the table fills over several sittings; the training checkpoints stay in the
gitignored work folder (only the shipped row's weights are committed).
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SUITES = ("standard", "heights", "lookalikes", "obstacle", "hard")
"""Every level, ``standard`` first (the rank correlation is against it)."""

RECIPE = (
    "--decoder subpixel --widths 32,64,128 --blocks 1 --sample-steps 1 --sampler-timesteps "
    "--ema-decay 0.999 --grasp-loss-weight 4"
)
"""The shipped recipe (issue 28's G), the same for every row."""

STEPS = 14000
"""Denoiser steps for every row: ``full``'s learning curve on the mix decided it (the README of
``benchmarks/results/mix_rows``)."""

AUTOENCODER = "benchmarks/results/recipes/c.release.pt"
"""The shipped ``full.pt``'s autoencoder, shared by every row (replays the mix's ground truth 40/40)."""


@dataclass(frozen=True)
class Row:
    """One row of the tables: the weights of ``variant``, read by ``judge``."""

    variant: str
    judge: str
    """``rgbd`` or ``rgb``: the policy ``evaluate --policy`` reads the videos with."""
    trains: bool = True
    """False: the row reads another row's weights (a judge swap trains nothing)."""
    val_every: int = 2000
    """Steps between its validations: ``full``'s curve, which sets the step count, every 1000; the
    others every 2000 (validation draws nothing from the training's random stream, so the
    cadence leaves the training as it is, and 7 validations save 15 minutes a row)."""


ROWS: dict[str, Row] = {
    "full": Row("full", "rgbd", val_every=1000),
    "trajectory-3d": Row("trajectory-3d", "rgbd"),
    "trajectory-2d": Row("trajectory-2d", "rgbd"),
    "point": Row("point", "rgbd"),
    "tora-sim": Row("tora-sim", "rgb"),
    "motionctrl-sim": Row("motionctrl-sim", "rgb"),
    "draganything-sim": Row("draganything-sim", "rgb"),
    "levitor-sim": Row("levitor-sim", "rgb"),
    "full-displacement": Row("full-displacement", "rgbd"),
    "full-rgb-judge": Row("full", "rgb", trains=False),
}
"""The rows in the order they are trained (``full`` first: its curve sets the step count)."""

RESULTS = Path("benchmarks/results/mix_rows")


def _run(argv: list[str]) -> None:
    print("$ d2a-bench " + shlex.join(argv), flush=True)
    done = subprocess.run([sys.executable, "-m", "d2a_bench", *argv])
    if done.returncode:  # the command said why on its own stderr; one line here, not a traceback
        raise SystemExit(f"d2a-bench {argv[0]} exited with {done.returncode}; the row stops here")


def checkpoint(args: argparse.Namespace, name: str) -> Path:
    """Where a row's resumable training checkpoint is (a judge swap: its variant's)."""
    return Path(args.work) / f"{ROWS[name].variant}.pt"


def weights(args: argparse.Namespace, name: str) -> Path:
    """The weights a row is scored with and its record read from: the work checkpoint (which
    generates with its weight average, as its release does), else, where the work folder was lost
    after the row completed, its float16 release kept here (``<variant>.release.pt``)."""
    work = checkpoint(args, name)
    release = RESULTS / f"{ROWS[name].variant}.release.pt"
    return work if work.is_file() or not release.is_file() else release


def train_argv(args: argparse.Namespace, name: str) -> list[str]:
    """The row's ``train-generator`` command line (without the program name)."""
    argv = ["train-generator", "--data", args.data, "--val", args.val, "--variant", ROWS[name].variant]
    argv += ["--out", str(checkpoint(args, name)), "--steps", str(args.steps)]
    argv += ["--autoencoder-from", AUTOENCODER, *shlex.split(RECIPE)]
    every = args.val_every or ROWS[name].val_every
    argv += ["--val-cases", str(args.val_cases), "--val-every", str(every)]
    if args.restart_from:
        argv += ["--restart-from", args.restart_from]
    return argv


def _trained_state(args: argparse.Namespace, name: str) -> dict[str, Any]:
    """The row's training state; one line and exit 1 when it has no checkpoint yet."""
    from d2a_bench.checkpoint_io import load_checkpoint

    ckpt = weights(args, name)
    if not ckpt.is_file():
        raise SystemExit(f"{name}: no checkpoint at {ckpt}; train it first (mix_rows.py train {name})")
    state: dict[str, Any] = load_checkpoint(ckpt)["state"]
    return state


def training_record(args: argparse.Namespace, name: str) -> dict[str, Any]:
    """What ``suite_comparisons.py`` prints beside a row: steps, CPU minutes, how it was trained."""
    state = _trained_state(args, name)
    vals = [e for e in state["log"] if "val_success" in e]
    return {
        "steps": int(state["step"]),
        "complete": bool(state.get("complete")),
        "denoiser_cpu_min": state.get("cpu_s", 0.0) / 60,
        "autoencoder_cpu_min": 0.0,  # shared, trained once for issue 28 (its card)
        "train_command": "d2a-bench " + shlex.join(train_argv(args, name)),
        "judge": ROWS[name].judge,
        "val_success": vals[-1]["val_success"] if vals else None,
        "val_policy_joint_mae_rad": vals[-1].get("val_policy_joint_mae_rad") if vals else None,
        **({} if ROWS[name].trains else {"weights_of": ROWS[name].variant}),
    }


def trained(args: argparse.Namespace, name: str) -> bool:
    """Whether the row's training checkpoint is complete."""
    from d2a_bench.checkpoint_io import load_checkpoint

    ckpt = weights(args, name)
    return ckpt.is_file() and bool(load_checkpoint(ckpt)["state"].get("complete"))


def train(args: argparse.Namespace, name: str) -> None:
    """The row's training, unless it trains nothing or is complete (a re-run would reload the data)."""
    if not ROWS[name].trains:
        return
    if trained(args, name):
        print(f"{name}: trained ({weights(args, name)})", flush=True)
        return
    _run(train_argv(args, name))


def score(args: argparse.Namespace, name: str) -> None:
    """Evaluate the row on each suite not kept yet, and keep its ``results.json``."""
    row = ROWS[name]
    record = training_record(args, name)
    if not record["complete"] and not args.partial:
        raise SystemExit(
            f"{name}: its training is not complete (step {record['steps']}); --partial scores it anyway"
        )
    for suite in args.suites:
        kept = RESULTS / suite / f"{name}.json"
        if kept.is_file():
            print(f"{name} on {suite}: kept in {kept}, skipped", flush=True)
            continue
        out = Path(args.work) / "eval" / suite / name
        argv = ["evaluate", "--method", "ours", "--variant", row.variant, "--policy", row.judge]
        argv += ["--method-option", f"checkpoint={weights(args, name)}", "--suite", suite]
        argv += ["--out", str(out), "--workers", str(args.workers), "--no-videos"]
        _run(argv)
        doc = json.loads((out / "results.json").read_text())
        doc["ablation"] = {**record, "evaluate_command": "d2a-bench " + shlex.join(argv)}
        kept.parent.mkdir(parents=True, exist_ok=True)
        kept.write_text(json.dumps(doc, indent=1))
        print(f"{name} on {suite}: {doc['success_rate']:.2f} success, kept in {kept}", flush=True)


def card(args: argparse.Namespace, name: str) -> None:
    """The row's model card (``<row>.md``) and validation log (``<row>.log.json``) beside its results."""
    from d2a_bench.generator.card import model_card

    if not ROWS[name].trains:
        raise SystemExit(f"{name} reads {ROWS[name].variant}'s weights: its card is that row's")
    log = _trained_state(args, name)["log"]
    ckpt = weights(args, name)
    command = (
        "python benchmarks/mix_rows.py train "
        + name
        + f"  # = d2a-bench {shlex.join(train_argv(args, name))}"
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    text = model_card(ckpt, command)
    if name != "full":
        text += "\nThe row's weights stay in the gitignored work folder (only the shipped row's ship).\n"
    (RESULTS / f"{name}.md").write_text(text)
    (RESULTS / f"{name}.log.json").write_text(json.dumps(log, indent=1))
    print(f"wrote {RESULTS / name}.md and .log.json")


def status(args: argparse.Namespace) -> None:
    from d2a_bench.checkpoint_io import load_checkpoint

    print("| row | judge | trained | " + " | ".join(SUITES) + " |")
    print("|---|---|---|" + "---|" * len(SUITES))
    for name, row in ROWS.items():
        ckpt = weights(args, name)
        progress = "no"
        if ckpt.is_file():
            state = load_checkpoint(ckpt)["state"]
            progress = f"{state['step']}/{args.steps}" + (
                "" if state.get("complete") else " (running or stopped)"
            )
        cells = []
        for suite in SUITES:
            kept = RESULTS / suite / f"{name}.json"
            cells.append(f"{json.loads(kept.read_text())['success_rate']:.2f}" if kept.is_file() else "")
        print(f"| {name} | {row.judge} | {progress} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("train", "score", "card", "status", "queue"))
    parser.add_argument("rows", nargs="*", help=f"rows ({', '.join(ROWS)}); default: every row")
    parser.add_argument("--data", default="data/mix2000", help="training episodes (the same for every row)")
    parser.add_argument("--val", default="data/mixval100", help="held-out episodes for validation")
    parser.add_argument("--work", default="checkpoints/work/i47", help="resumable checkpoints and runs")
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--val-cases", type=int, default=40)
    parser.add_argument("--val-every", type=int, help="steps between validations (default: the row's)")
    parser.add_argument("--suites", type=lambda s: s.split(","), default=list(SUITES))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--partial", action="store_true", help="score a row whose training is not complete")
    parser.add_argument(
        "--restart-from",
        metavar="RELEASE",
        help="one row whose work checkpoint is lost: go on from its float16 release (a fresh optimizer)",
    )
    args = parser.parse_args()
    for flag in ("steps", "val_cases", "val_every", "workers"):
        value = getattr(args, flag)
        if value is not None and value < 1:
            parser.error(f"--{flag.replace('_', '-')} must be at least 1, not {value}")
    unknown = [r for r in args.rows if r not in ROWS]
    if unknown:
        parser.error(f"unknown rows {unknown}; choose from {', '.join(ROWS)}")
    if args.restart_from and (len(args.rows) != 1 or args.command not in ("train", "queue")):
        parser.error("--restart-from goes on with one row's training: train or queue, one row")
    if args.restart_from and not Path(args.restart_from).is_file():
        parser.error(f"--restart-from {args.restart_from}: not a release file")
    if args.command == "status":
        status(args)
        return
    for name in args.rows or list(ROWS):
        if args.command in ("train", "queue"):
            train(args, name)
        if args.command == "queue" and ROWS[name].trains:
            card(args, name)
        if args.command in ("score", "queue"):
            score(args, name)
        if args.command == "card":
            card(args, name)


if __name__ == "__main__":
    main()

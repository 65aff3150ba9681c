"""The conditioning ablation (the paper's Tables 2-3): every variant trained alike, then scored.

Each variant is trained through the command line with the same data, the same
autoencoder (``--autoencoder-from``, so only the denoiser differs), the same
number of denoiser steps and the same seed, then evaluated on a suite with
``--method ours --variant V``. Both stages resume: re-running the same command
continues an interrupted training and an evaluation reuses its finished cases.
The script ends with a table of every evaluated variant (``d2a-bench report``'s
paired comparison follows for this sitting's runs) and says, pair by pair,
whether the paper's ordering (full >= 3-D >= 2-D >= point >= first frame)
holds here for success and for trajectory error. It reports what it
measures; nothing is tuned toward the ordering.

    python benchmarks/bench_ablation.py --data data/train --val data/val \\
        --autoencoder-from d2a_bench/generator/checkpoints/full.pt --steps 3000 --work runs/ablation \\
        [--variants first-frame,point] [--suite standard] [--workers 2] [--keep benchmarks/results/ablation]

``--keep DIR`` copies each finished evaluation's ``results.json`` to ``DIR/<variant>.json``
and counts the variants already there, so the table can be completed over several sittings
(or machines) without keeping the training checkpoints. ``--trained VARIANT=CHECKPOINT`` scores
a checkpoint already trained with the same recipe as that variant's row instead of training
one (issue 29's ``full`` row is the shipped ``full.pt``: ``--trained full=full``); its record
then carries the checkpoint's own steps and CPU minutes and names where it came from.
"""

from __future__ import annotations

import argparse
import itertools
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ORDER = ("full", "trajectory-3d", "trajectory-2d", "point", "first-frame")
"""The paper's ordering, strongest conditioning first (first-frame-depth sits outside it)."""


def run(argv: list[str]) -> None:
    print("$ d2a-bench " + " ".join(argv), flush=True)
    subprocess.run([sys.executable, "-m", "d2a_bench", *argv], check=True)


def _trained(pairs: list[str]) -> dict[str, tuple[str, Path]]:
    """``--trained VARIANT=CHECKPOINT`` (a path or a shipped generator's name) as
    variant -> (what was given, the file)."""
    from d2a_bench.generator.checkpoint import resolve_generator

    out = {}
    for pair in pairs:
        variant, sep, where = pair.partition("=")
        if not sep or not where:
            raise SystemExit(f"--trained {pair!r}: expected VARIANT=CHECKPOINT")
        out[variant.strip()] = (where.strip(), Path(resolve_generator(where.strip())))
    return out


def _steps(checkpoint: Path) -> int:
    from d2a_bench.checkpoint_io import load_checkpoint

    return int(load_checkpoint(checkpoint)["state"]["step"])


def _val_joint_mae(checkpoint: Path) -> float | None:
    from d2a_bench.checkpoint_io import load_checkpoint

    if not checkpoint.is_file():
        return None
    state = load_checkpoint(checkpoint)["state"]
    vals = [e["val_policy_joint_mae_rad"] for e in state["log"] if "val_policy_joint_mae_rad" in e]
    return vals[-1] if vals else None


def _training_cpu(checkpoint: Path) -> dict[str, float]:
    """The run's recorded CPU minutes: the denoiser's, and the shared autoencoder stage's."""
    from d2a_bench.checkpoint_io import load_checkpoint

    state = load_checkpoint(checkpoint)["state"]
    return {
        "denoiser_cpu_min": state.get("cpu_s", 0.0) / 60,
        "autoencoder_cpu_min": state.get("autoencoder", {}).get("cpu_s", 0.0) / 60,
    }


def ordering_lines(results: dict[str, dict[str, Any]]) -> list[str]:
    """For each adjacent pair of ORDER present in ``results``: does the stronger one do at least as well?
    (success with the paired sign test, trajectory error with the paired per-seed difference)"""
    from d2a_bench.evaluation.paper_table import ordering_line

    present = [v for v in ORDER if v in results]
    return [ordering_line(s, results[s], w, results[w]) for s, w in itertools.pairwise(present)]


def _train(args: argparse.Namespace, variant: str, ckpt: Path) -> None:
    """One row's ``train-generator`` run (resumes an interrupted one at ``ckpt``)."""
    train = ["train-generator", "--data", args.data, "--out", str(ckpt), "--variant", variant]
    train += ["--steps", str(args.steps), "--autoencoder-from", args.autoencoder_from, "--device", "cpu"]
    train += shlex.split(args.train_args)
    if args.val:
        train += [
            "--val",
            args.val,
            "--val-cases",
            str(args.val_cases),
            "--val-every",
            str(args.val_every),
        ]
    run(train)


def main() -> None:
    from d2a_bench.generator.variants import VARIANTS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="training dataset (the same for every variant)")
    parser.add_argument("--val", help="held-out dataset for the training-time validation figures")
    parser.add_argument("--autoencoder-from", required=True, help="the autoencoder every variant shares")
    parser.add_argument("--steps", type=int, default=3000, help="denoiser steps per variant (default 3000)")
    parser.add_argument("--val-cases", type=int, default=8, help="validation cases sampled (default 8)")
    parser.add_argument("--val-every", type=int, default=1500, help="steps between validations")
    parser.add_argument("--work", required=True, help="checkpoints and evaluation runs go here")
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated (default: all)")
    parser.add_argument("--suite", default="standard")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--keep", help="copy finished results.json here as <variant>.json; count those there")
    parser.add_argument(
        "--train-args",
        default="",
        help="more train-generator flags, the same for every variant, as one string (the shipped "
        "recipe's: see the README); recorded with each kept result",
    )
    parser.add_argument(
        "--trained",
        action="append",
        default=[],
        metavar="VARIANT=CHECKPOINT",
        help="score this checkpoint, trained with the same recipe, as the variant's row instead of "
        "training one (repeatable; e.g. full=full, the shipped full.pt)",
    )
    args = parser.parse_args()
    trained = _trained(args.trained)

    work = Path(args.work)
    keep = Path(args.keep) if args.keep else None
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    unknown = [v for v in variants if v not in VARIANTS]
    unknown += [v for v in trained if v not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown}; choose from {', '.join(VARIANTS)}")
    runs: dict[str, Path] = {}
    minutes: dict[str, float] = {}
    for variant in variants:
        if keep is not None and (keep / f"{variant}.json").is_file():
            print(f"{variant}: kept results in {keep}, skipped", flush=True)
            continue
        ckpt = trained[variant][1] if variant in trained else work / f"{variant}.pt"
        start = time.monotonic()
        if variant not in trained:
            _train(args, variant, ckpt)
        minutes[variant] = (time.monotonic() - start) / 60
        out = work / f"eval-{variant}"
        run(
            [
                *(
                    "evaluate",
                    "--method",
                    "ours",
                    "--variant",
                    variant,
                    "--method-option",
                    f"checkpoint={ckpt}",
                ),
                *("--suite", args.suite, "--out", str(out), "--workers", str(args.workers)),
            ]
        )
        runs[variant] = out / "results.json"
        if keep is not None:
            keep.mkdir(parents=True, exist_ok=True)
            doc = json.loads(runs[variant].read_text())
            doc["ablation"] = {
                "steps": _steps(ckpt) if variant in trained else args.steps,
                "train_args": args.train_args,
                "val_policy_joint_mae_rad": _val_joint_mae(ckpt),
                **_training_cpu(ckpt),
                **({"trained": trained[variant][0]} if variant in trained else {}),
            }
            (keep / f"{variant}.json").write_text(json.dumps(doc, indent=1))

    results: dict[str, dict[str, Any]] = {}
    for variant in VARIANTS:
        kept = keep / f"{variant}.json" if keep else None
        path = kept if kept is not None and kept.is_file() else runs.get(variant)
        if path is not None:
            results[variant] = json.loads(Path(path).read_text())
    print()
    print(
        "| variant | steps | success [%] (95 % CI) | traj. L1 [px] | depth PSNR [dB] | val joint MAE [rad] |"
    )
    print("|---|---|---|---|---|---|")
    for variant, doc in results.items():
        ab = doc.get("ablation", {})
        steps = ab.get("steps", args.steps)
        mae = ab.get("val_policy_joint_mae_rad", _val_joint_mae(work / f"{variant}.pt"))
        low, high = doc["success_ci95"]
        psnr = doc.get("depth_psnr_db")
        print(
            f"| {VARIANTS[variant].label} | {steps} | {100 * doc['success_rate']:.1f} "
            f"({100 * low:.1f}-{100 * high:.1f}) | {doc['traj_l1_px']:.2f} | "
            f"{'n/a' if psnr is None else f'{psnr:.1f}'} | {'n/a' if mae is None else f'{mae:.4f}'} |"
        )
    print()
    for line in ordering_lines(results):
        print(line)
    for variant, value in minutes.items():
        print(f"{variant}: training {value:.1f} min this sitting")
    if runs:  # the paired per-seed comparison of this sitting's runs
        run(["report", *(str(p.parent) for p in runs.values())])


if __name__ == "__main__":
    main()

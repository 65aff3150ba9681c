"""Design choices of the tiny generator at equal CPU time: short training runs, then what the policy reads.

Each design is the default ``tiny`` config with a few fields changed (see
``DESIGNS``). Every run trains on the same data with the same autoencoder for
about ``--cpu-minutes`` of process CPU time (steps calibrated from the design's
own first steps), then samples the validation cases and reports the shipped
policy's joint error (joints 1-6), the replay success and the tracker's
trajectory error. Runs are kept in ``--out`` (a re-run reuses finished ones).

    python benchmarks/bench_generator_design.py --data data/train --val data/val \\
        [--designs x0-bias1,x0-uniform] [--cpu-minutes 15] [--episodes 400] [--out runs/design]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

_INDEPENDENT = {"noise_sharing": 0.0}
DESIGNS: dict[str, dict[str, dict[str, Any]]] = {
    # The objective, with independent noise a frame.
    "x0-bias1": {"config": _INDEPENDENT},
    "x0-uniform": {"config": _INDEPENDENT, "train": {"timestep_bias": 0.0}},
    "x0-bias3": {"config": _INDEPENDENT, "train": {"timestep_bias": 3.0}},
    # The default: x0, timestep bias 1, half the noise variance shared by the frames.
    "x0-bias1-shared-noise": {},
    # Alternatives to the default's layout.
    "no-temporal-attention": {"unet": {"temporal_levels": ()}},
    "modalities-along-time": {"unet": {"modalities_along_time": True}},
}
"""Name -> overrides of the defaults of ``GeneratorConfig`` (``config``), ``UNetConfig`` (``unet``)
and ``GeneratorTrainConfig`` (``train``); ``x0-bias1-shared-noise`` is the default itself."""


def _configs(name: str, val_cases: int) -> tuple[Any, Any]:
    from d2a_bench.generator.configuration_generator import GeneratorConfig, GeneratorTrainConfig

    spec = DESIGNS[name]
    base = GeneratorConfig()
    cfg = replace(base, **spec.get("config", {}), unet=replace(base.unet, **spec.get("unet", {})))
    train = replace(GeneratorTrainConfig(), val_cases=val_cases, **spec.get("train", {}))
    return cfg, train


def _cpu_per_step(cfg: Any, train: Any, data: Path, autoencoder: Path, work: Path) -> float:
    """Process CPU seconds a step, from a short run of the design (its first steps are dropped)."""
    from d2a_bench.generator.factory import train_generator

    path = work / "calibrate.pt"
    path.unlink(missing_ok=True)
    state = train_generator(
        data,
        path,
        cfg,
        replace(train, steps=24, checkpoint_every=8),
        autoencoder_from=autoencoder,
        progress=False,
    )
    log = [e for e in state["log"] if "cpu_s" in e]
    return (log[-1]["cpu_s"] - log[0]["cpu_s"]) / (log[-1]["step"] - log[0]["step"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--val", required=True)
    parser.add_argument("--designs", default=",".join(DESIGNS))
    parser.add_argument("--cpu-minutes", type=float, default=15.0)
    parser.add_argument("--episodes", type=int, default=400, help="training episodes (a prefix of --data)")
    parser.add_argument("--val-cases", type=int, default=16)
    parser.add_argument("--autoencoder", default="d2a_bench/generator/checkpoints/full.pt")
    parser.add_argument("--out", default="runs/design")
    args = parser.parse_args()

    from d2a_bench.generator.factory import train_generator

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = _subset(Path(args.data), args.episodes, out)
    rows = []
    for name in args.designs.split(","):
        result_file = out / f"{name}.json"
        if result_file.is_file():
            rows.append(json.loads(result_file.read_text()))
            continue
        cfg, train = _configs(name, args.val_cases)
        per_step = _cpu_per_step(cfg, train, data, Path(args.autoencoder), out)
        steps = max(50, int(args.cpu_minutes * 60 / per_step))
        start = time.process_time()
        state = train_generator(
            data,
            out / f"{name}.pt",
            cfg,
            replace(train, steps=steps, val_every=steps),
            val_dir=Path(args.val),
            autoencoder_from=Path(args.autoencoder),
        )
        last = [e for e in state["log"] if "val_policy_joint_mae_rad" in e][-1]
        row = {
            "design": name,
            "steps": steps,
            "cpu_s_per_step": per_step,
            "train_cpu_min": state["cpu_s"] / 60,
            "bench_cpu_min": (time.process_time() - start) / 60,
            **{k: v for k, v in last.items() if k.startswith("val_")},
        }
        result_file.write_text(json.dumps(row, indent=1))
        rows.append(row)
    print(
        f"\n{args.episodes} training episodes, {args.val_cases} validation cases, "
        f"~{args.cpu_minutes:g} CPU-min each\n"
    )
    print(
        "| design | steps | CPU-s/step | joint MAE 1-6 [rad] | success | traj L1 [px] | pixel L1 "
        "| sample [s] |\n|---|---|---|---|---|---|---|---|"
    )
    for r in rows:
        print(
            f"| {r['design']} | {r['steps']} | {r['cpu_s_per_step']:.2f} "
            f"| {r['val_policy_joint_mae_rad']:.4f} | {r['val_success']:.2f} | {r['val_traj_l1_px']:.2f} "
            f"| {r['val_pixel_l1']:.4f} | {r['val_sample_s']:.1f} |"
        )


def _subset(data: Path, episodes: int, out: Path) -> Path:
    """A dataset folder of the first ``episodes`` successful episodes of ``data`` (links, no copies)."""
    from d2a_bench.dataset.reader import read_manifest

    manifest = read_manifest(data)
    if len(manifest["episodes"]) <= episodes:
        return data
    sub = out / f"data-{episodes}"
    if not (sub / "manifest.json").is_file():
        sub.mkdir(parents=True, exist_ok=True)
        kept = [e for e in manifest["episodes"] if e["success"]][:episodes]
        for entry in kept:
            link = sub / entry["path"]
            if not link.exists():
                link.parent.mkdir(parents=True, exist_ok=True)
                link.symlink_to((data / entry["path"]).resolve())
        for name in ("dataset.json", "card.md", "metadata.json"):
            if (data / name).is_file():
                (sub / name).write_text((data / name).read_text())
        (sub / "manifest.json").write_text(json.dumps({**manifest, "episodes": kept}, indent=1))
    return sub


if __name__ == "__main__":
    main()

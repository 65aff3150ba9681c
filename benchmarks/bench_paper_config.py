"""The paper config's costs: a tiny random CogVideoX on this CPU, and the real size from its config.

For the tiny random model (``d2a_bench.generator.cogvideox.random_cogvideox``, saved as a pretrained folder
and read back by the real loading code), one ``train-generator --config paper`` step on
D2A-PickPlace-v0's 49 frames of 128x128, each setting in a fresh process: the folder's load time,
the step's wall and CPU time, and the process's peak memory (at this size dominated by the
VAE encoding 49 frames, not by the transformer). Then the parameter counts the paper config has
at CogVideoX-Fun-5B's size, computed from its transformer config (nothing built), and the
memory their training state needs a GPU.

    python benchmarks/bench_paper_config.py [--work DIR]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_step(folder: Path, data: Path, out: Path, gradient_checkpointing: bool, lora_rank: int) -> None:
    """Runs in its own process: one training step; prints its figures as JSON."""
    from dataclasses import replace

    from d2a_bench.generator.cogvideox.training_cogvideox import train_cogvideox
    from d2a_bench.generator.configuration_generator import CogVideoXConfig, paper_train_config, preset

    cfg = preset("paper", pretrained=str(folder))
    cog = CogVideoXConfig(str(folder), 128, lora_rank, gradient_checkpointing)  # bfloat16 weights
    cfg = replace(cfg, frames=49, cogvideox=cog, object_encoder="patch-projection", object_dim=64)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    cpu, wall = time.process_time(), time.monotonic()
    state = train_cogvideox(
        data, out, cfg, paper_train_config(steps=1, batch=1), progress=False, device="cpu"
    )
    figures = {
        "load_s": state["load_s"],
        "step_s": state["wall_s"],
        "process_cpu_s": time.process_time() - cpu,
        "process_wall_s": time.monotonic() - wall,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "rss_before_mb": before / 1024,
    }
    print(json.dumps(figures))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", help="folder for the tiny model and data (default: a temporary one)")
    parser.add_argument("--one-step", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one_step:
        folder, data, out, ckpt, lora = args.one_step
        one_step(Path(folder), Path(data), Path(out), ckpt == "1", int(lora))
        return

    from d2a_bench.cli import main as cli
    from d2a_bench.generator.cogvideox.modeling_cogvideox import (
        COGVIDEOX_FUN_5B_TRANSFORMER,
        transformer_parameters,
    )
    from d2a_bench.generator.cogvideox.random_cogvideox import save_tiny_cogvideox

    work = Path(args.work or tempfile.mkdtemp(prefix="d2a_paper_"))
    folder = save_tiny_cogvideox(work / "cogvideox")
    data = work / "data"
    if not data.is_dir():
        cli(["generate", "--episodes", "2", "--seed", "0", "--out", str(data)])
    print()
    print(
        "| tiny random CogVideoX, 1 step, batch 1 | load [s] | step [s] | process CPU [s] | peak RSS [MB] |"
    )
    print("|---|---|---|---|---|")
    for ckpt, lora in ((True, 0), (False, 0), (True, 4)):
        out = work / f"step_{int(ckpt)}_{lora}.pt"
        out.unlink(missing_ok=True)
        cmd = [
            sys.executable,
            __file__,
            "--one-step",
            str(folder),
            str(data),
            str(out),
            str(int(ckpt)),
            str(lora),
        ]
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        f = json.loads(done.stdout.strip().splitlines()[-1])
        label = f"gradient checkpointing {'on' if ckpt else 'off'}" + (f", LoRA rank {lora}" if lora else "")
        print(
            f"| {label} | {f['load_s']:.2f} | {f['step_s']:.2f} | {f['process_cpu_s']:.1f} "
            f"| {f['peak_rss_mb']:.0f} |"
        )
    cfg = COGVIDEOX_FUN_5B_TRANSFORMER
    d = cfg["num_attention_heads"] * cfg["attention_head_dim"]
    base = transformer_parameters(cfg)
    full = transformer_parameters(cfg, 1024)
    lora64 = cfg["num_layers"] * 4 * 64 * (d + d)  # q, k, v, out: A (r x d) and B (d x r) each
    print()
    print("| at CogVideoX-Fun-V1.1-5b-InP's size (from its config) | parameters |")
    print("|---|---|")
    print(f"| pretrained transformer | {base / 1e9:.3f} B |")
    print(f"| + fusion blocks and object projection (DINOv2, 1024 channels) | {(full - base) / 1e6:.1f} M |")
    print(f"| paper config, trained in full | {full / 1e9:.3f} B |")
    trained = (lora64 + full - base) / 1e6
    print(f"| trained with --lora-rank 64 (adapters + the new layers) | {trained:.1f} M |")
    print()
    print("| weights + gradients + AdamW state a GPU (data parallel, activations aside) | GB |")
    print("|---|---|")
    lora_trained = lora64 + full - base
    rows = (
        ("full fine-tuning, float32 weights (4 + 4 + 8 bytes a parameter)", 16 * full),
        ("full fine-tuning, bfloat16 weights (2 + 2 + 4), the default", 8 * full),
        (
            "--lora-rank 64: frozen bfloat16 weights + trained adapters (2 + 2 + 4)",
            2 * full + 6 * lora_trained,
        ),
    )
    for label, size in rows:
        print(f"| {label} | {size / 1e9:.0f} |")


if __name__ == "__main__":
    main()

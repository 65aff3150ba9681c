"""A fingerprint of short training runs: did a refactor change what training computes?

Trains the policy (its autoencoder stage, then the policy) and the tiny generator (its
autoencoder stage, then the denoiser) a few steps each on three episodes (seeds 100..102,
generated into ``--work`` once), in float32, and prints a SHA-256 of each part's weights. Run it
at two commits (``PYTHONPATH=<checkout> python benchmarks/training_fingerprint.py``, the same
``--work``); identical digests mean bit-identical training. It is not a speed benchmark: the CPU
time is printed only to size the run.

    python benchmarks/training_fingerprint.py [--work /tmp/d2a_fingerprint] [--ae-steps 20]
"""

from __future__ import annotations

import argparse
import hashlib
import shutil
import time
from pathlib import Path


def _digest(weights: dict) -> str:
    h = hashlib.sha256()
    for name in sorted(weights):
        h.update(name.encode())
        h.update(weights[name].detach().float().contiguous().numpy().tobytes())
    return h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=Path("/tmp/d2a_fingerprint"))
    parser.add_argument("--ae-steps", type=int, default=20)
    args = parser.parse_args()

    import torch

    from d2a_bench.checkpoint_io import load_checkpoint
    from d2a_bench.dataset.generate import generate_dataset
    from d2a_bench.generator.configuration_generator import GeneratorConfig, GeneratorTrainConfig

    try:
        from d2a_bench.generator.factory import train_generator
    except ImportError:  # a checkout from before issue 26's layout, to compare against
        from d2a_bench.generator.training import train_generator  # type: ignore[no-redef]
    from d2a_bench.policy.configuration_policy import TrainConfig
    from d2a_bench.policy.training import train_policy

    data = args.work / "data"
    if not (data / "manifest.json").is_file():
        generate_dataset("D2A-PickPlace-v0", 3, 100, data, workers=1, progress=False)
    runs = args.work / "runs"
    shutil.rmtree(runs, ignore_errors=True)
    start = time.process_time()
    policy = TrainConfig(ae_steps=args.ae_steps, ae_batch=8, steps=3, batch=2, checkpoint_every=5, threads=1)
    train_policy(data, runs / "policy.pt", train=policy, progress=False)
    generator = GeneratorTrainConfig(
        ae_steps=args.ae_steps, ae_batch=8, steps=2, batch=1, checkpoint_every=5, threads=1, dtype="float32"
    )
    train_generator(data, runs / "generator.pt", GeneratorConfig(), generator, progress=False)
    cpu_s = time.process_time() - start
    torch.set_num_threads(1)
    gen = load_checkpoint(runs / "generator.pt")
    parts = {
        "policy (autoencoder + policy)": load_checkpoint(runs / "policy.pt")["model"],
        "generator autoencoder": gen["autoencoder"],
        "generator U-Net": gen["model"],
    }
    print(f"| part | tensors | sha256[:16] |  ({cpu_s:.0f} s CPU)")
    print("|---|---|---|")
    for name, weights in parts.items():
        print(f"| {name} | {len(weights)} | {_digest(weights)} |")


if __name__ == "__main__":
    main()

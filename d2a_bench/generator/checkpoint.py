"""Generator checkpoints: what a training run writes, and loading one into a pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
from d2a_bench.errors import CheckpointError
from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.generator.pipeline import Draw2ActPipeline, build_denoiser
from d2a_bench.policy.modeling_autoencoder import FrameAutoencoder

GENERATOR_SCHEMA = "d2a-bench/generator/1"
SHIPPED_DIR = Path(__file__).resolve().parent / "checkpoints"
"""Shipped generator checkpoints, ``<variant>.pt`` with a model card ``<variant>.md`` beside each."""


class GeneratorCheckpointError(CheckpointError):
    """A generator checkpoint is missing, corrupt, or of another version."""


def resolve_generator(name_or_path: str | Path) -> Path:
    """A variant name names a shipped checkpoint; anything else is a path."""
    shipped = SHIPPED_DIR / f"{name_or_path}.pt"
    if "/" not in str(name_or_path) and shipped.is_file():
        return shipped
    return Path(name_or_path)


def file_digest(path: Path) -> str:
    """A short content hash of a checkpoint file (what the evaluator's video cache keys on)."""
    from d2a_bench.digests import file_sha256

    return file_sha256(path)[:16]


def read_checkpoint(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise GeneratorCheckpointError(
            f"no generator checkpoint at {path}; train one with d2a-bench train-generator"
        )
    try:
        ckpt = load_checkpoint(path)
    except CheckpointError as exc:
        raise GeneratorCheckpointError(str(exc)) from None
    if ckpt.get("schema") != GENERATOR_SCHEMA:
        raise GeneratorCheckpointError(
            f"{path} is not a d2a-bench generator checkpoint of schema {GENERATOR_SCHEMA}"
        )
    return ckpt


def load_generator(name_or_path: str | Path, threads: int | None = None) -> Draw2ActPipeline:
    """A trained generator, by shipped variant name (``full``, ...) or checkpoint path."""
    from d2a_bench.generator.configuration_generator import VARIANTS

    path = resolve_generator(name_or_path)
    if str(name_or_path) in VARIANTS and not path.is_file():
        raise GeneratorCheckpointError(
            f"no shipped checkpoint for the '{name_or_path}' variant ({SHIPPED_DIR / f'{name_or_path}.pt'}); "
            f"train one with d2a-bench train-generator --variant {name_or_path} and pass "
            "--method-option checkpoint=PATH"
        )
    ckpt = read_checkpoint(path)
    if threads:
        torch.set_num_threads(threads)
    cfg = GeneratorConfig.from_dict(ckpt["generator_config"])
    text = Draw2ActPipeline.text_encoder(cfg)
    model = build_denoiser(cfg, text.dim)
    model.load_state_dict({k: v.float() for k, v in ckpt["model"].items()})
    ae = FrameAutoencoder(cfg.autoencoder)
    ae.load_state_dict({k: v.float() for k, v in ckpt["autoencoder"].items()})
    return Draw2ActPipeline(cfg, ae, model, text)


def export_release(checkpoint: Path, release: Path) -> Path:
    """A shippable copy: weights in float16 (sampling runs in float32), configs and logs, no optimizer."""
    ckpt = read_checkpoint(checkpoint)
    keep = {
        k: ckpt[k]
        for k in ("schema", "generator_config", "train_config", "state", "train_seeds", "val_seeds")
    }
    keep["model"] = {k: v.half() if v.is_floating_point() else v for k, v in ckpt["model"].items()}
    keep["autoencoder"] = {
        k: v.half() if v.is_floating_point() else v for k, v in ckpt["autoencoder"].items()
    }
    release.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(release, keep)
    return release

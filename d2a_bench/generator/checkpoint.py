"""Generator checkpoints: what a training run writes, and loading one into a pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
from d2a_bench.errors import CheckpointError, InvalidArgumentError
from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.generator.interface import GeneratorPipeline
from d2a_bench.generator.pipeline import Draw2ActPipeline, build_denoiser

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


def load_generator(
    name_or_path: str | Path, threads: int | None = None, dtype: str = "auto"
) -> GeneratorPipeline:
    """A trained generator, by shipped variant name (``full``, ...) or checkpoint path: a
    ``Draw2ActPipeline`` (tiny config) or a ``CogVideoXDraw2ActPipeline`` (paper config).

    ``dtype``: what its denoiser computes in (``d2a_bench.precision.DTYPES``; ``auto`` takes
    bfloat16 only where the device has it natively), whatever the checkpoint was trained in."""
    from d2a_bench.precision import check_dtype

    check_dtype(dtype)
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
    try:
        cfg = GeneratorConfig.from_dict(ckpt["generator_config"])
    except InvalidArgumentError as exc:
        raise GeneratorCheckpointError(f"{path}: {exc}") from None
    if cfg.backbone == "cogvideox":
        return load_cogvideox_generator(path, ckpt, cfg, dtype)
    text = Draw2ActPipeline.text_encoder(cfg)
    model = build_denoiser(cfg, text.dim)
    model.load_state_dict({k: v.float() for k, v in ckpt["model"].items()})
    ae = FrameAutoencoder(cfg.autoencoder)
    ae.load_state_dict({k: v.float() for k, v in ckpt["autoencoder"].items()})
    return Draw2ActPipeline(cfg, ae, model, text, dtype)


def load_cogvideox_generator(
    path: Path, ckpt: dict[str, Any], cfg: GeneratorConfig, dtype: str = "auto"
) -> GeneratorPipeline:
    """A paper-config checkpoint on top of its pretrained folder: the folder it was trained on when
    it is still there, else ``$D2A_COGVIDEOX_WEIGHTS``; the transformer's config must match."""
    import os

    from d2a_bench.generator.modeling_cogvideox import load_trained, transformer_config
    from d2a_bench.generator.pipeline_cogvideox import (
        WEIGHTS_ENV,
        CogVideoXDraw2ActPipeline,
        build_model,
        load_pretrained,
    )

    recorded = ckpt.get("pretrained", {})
    folder = recorded.get("folder", "")
    if not folder or not Path(folder).is_dir():
        folder = os.environ.get(WEIGHTS_ENV, "") or folder
    assert cfg.cogvideox is not None
    parts = load_pretrained(folder, dtype=cfg.cogvideox.dtype)
    config = recorded.get("transformer_config")
    if config is not None and transformer_config(parts.transformer) != config:
        raise GeneratorCheckpointError(
            f"{path} was trained on another transformer than {parts.folder}/transformer (its config differs)"
        )
    model = build_model(cfg, parts).to(cfg.cogvideox.dtype)
    load_trained(model, ckpt["model"])
    model.eval()
    return CogVideoXDraw2ActPipeline(cfg, parts, model, dtype)


def export_release(checkpoint: Path, release: Path) -> Path:
    """A shippable copy: weights in float16 (loaded back as float32), configs and logs, no optimizer."""
    ckpt = read_checkpoint(checkpoint)
    keep: dict[str, Any] = {
        k: ckpt[k]
        for k in (
            "schema",
            "generator_config",
            "train_config",
            "state",
            "train_seeds",
            "val_seeds",
            "pretrained",
        )
        if k in ckpt
    }
    for part in ("model", "autoencoder"):  # a paper-config checkpoint has no autoencoder of its own
        if part in ckpt:
            keep[part] = {k: v.half() if v.is_floating_point() else v for k, v in ckpt[part].items()}
    release.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(release, keep)
    return release


def read_resumable(out: Path, cfg: GeneratorConfig) -> dict[str, Any] | None:
    """The checkpoint at ``out`` to resume, None when there is none; refuses one of another config."""
    if not out.is_file():
        return None
    ckpt = load_checkpoint(out)
    # Compared as configs, so that a field added since (at its default) does not count as a change.
    if ckpt.get("schema") != GENERATOR_SCHEMA or GeneratorConfig.from_dict(ckpt["generator_config"]) != cfg:
        raise InvalidArgumentError(f"{out} was trained with another config or variant; choose a new --out")
    if "optimizer" not in ckpt:
        raise InvalidArgumentError(
            f"{out} is a release checkpoint (no optimizer state) and cannot be resumed"
        )
    return ckpt

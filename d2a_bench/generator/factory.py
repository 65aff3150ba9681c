"""The one module that knows both backbones: loading a trained generator, training one.

Everything else in ``d2a_bench.generator`` is shared by the backbones and imports neither
family's code (``unet``, ``cogvideox``); each family imports the shared parts. A new backbone is a
sub-package beside those two, a ``Backbone`` config (``configuration_generator``) and a branch in
each function here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.checkpoint import GeneratorCheckpointError, read_checkpoint, resolve_generator
from d2a_bench.generator.configuration_generator import GeneratorConfig, GeneratorTrainConfig
from d2a_bench.generator.interface import GeneratorPipeline
from d2a_bench.precision import check_dtype


def load_generator(
    name_or_path: str | Path, threads: int | None = None, dtype: str = "auto"
) -> GeneratorPipeline:
    """A trained generator, by shipped variant name (``full``, ...) or checkpoint path: a
    ``Draw2ActPipeline`` (tiny config) or a ``CogVideoXDraw2ActPipeline`` (paper config).

    ``dtype``: what its denoiser computes in (``d2a_bench.precision.DTYPES``; ``auto`` takes
    bfloat16 only where the device has it natively), whatever the checkpoint was trained in."""
    check_dtype(dtype)
    path = resolve_generator(name_or_path)
    ckpt = read_checkpoint(path)
    if int((ckpt.get("state") or {}).get("step", 1)) < 1:
        raise GeneratorCheckpointError(
            f"{path} holds an untrained generator (0 denoiser steps): finish its training with "
            "train-generator --out on the same file"
        )
    if threads:
        torch.set_num_threads(threads)
    try:
        cfg = GeneratorConfig.from_dict(ckpt["generator_config"])
    except InvalidArgumentError as exc:
        raise GeneratorCheckpointError(f"{path}: {exc}") from None
    if cfg.backbone == "cogvideox":
        from d2a_bench.generator.cogvideox import pipeline_cogvideox

        return pipeline_cogvideox.from_checkpoint(path, ckpt, cfg, dtype)
    from d2a_bench.generator.unet import pipeline_unet

    return pipeline_unet.from_checkpoint(ckpt, cfg, dtype)


def train_generator(
    data_dir: Path,
    out: Path,
    config: GeneratorConfig | None = None,
    train: GeneratorTrainConfig | None = None,
    val_dir: Path | None = None,
    autoencoder_from: Path | None = None,
    progress: bool = True,
    device: str = "auto",
    restart_from: Path | None = None,
) -> dict[str, Any]:
    """Trains (or resumes) the generator checkpoint ``out`` with its backbone's trainer
    (``unet.training_unet`` or ``cogvideox.training_cogvideox``); data-parallel under ``torchrun``.

    Args:
        data_dir: A dataset from ``d2a-bench generate``.
        out: Checkpoint file; an unfinished one is resumed, a finished one trained further when
            ``train.steps`` exceeds its steps.
        config: The generator (variant and backbone included); default the ``tiny`` preset's.
        train: Training settings; default the backbone's (``paper_train_config`` for CogVideoX).
        val_dir: Held-out episodes for validation samples (never trained on).
        autoencoder_from: U-Net only: an autoencoder or generator checkpoint whose autoencoder to
            reuse (skips stage 1, which otherwise writes ``<out stem>.autoencoder.pt`` beside ``out``).
        device: ``auto`` (this process's GPU if torch sees one, else the CPU), ``cpu`` or ``cuda``.
        restart_from: U-Net only: when ``out`` does not exist, a release of the same run
            (``export_release``) to go on from with a fresh optimizer (the resumable checkpoint
            lost); its model card says so.

    Returns:
        The run's state: steps, wall time and its log of losses and validation figures.
    """
    from d2a_bench.checkpoint_io import check_checkpoint_target

    out = check_checkpoint_target(out)
    config = config or GeneratorConfig()
    if config.backbone == "cogvideox":
        from d2a_bench.generator.cogvideox.training_cogvideox import train_cogvideox

        if autoencoder_from is not None:
            raise InvalidArgumentError(
                "--config paper uses its pretrained folder's VAE, not --autoencoder-from"
            )
        if restart_from is not None:
            raise InvalidArgumentError("--restart-from is for --config tiny; resume --out instead")
        return train_cogvideox(data_dir, out, config, train, val_dir, progress=progress, device=device)
    from d2a_bench.generator.unet.training_unet import train_unet

    return train_unet(data_dir, out, config, train, val_dir, autoencoder_from, progress, device, restart_from)

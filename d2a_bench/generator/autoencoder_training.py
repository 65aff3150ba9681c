"""Stage 1 of ``train-generator``: the generator's frame autoencoder, resumable.

The same architecture as the policy's (``FrameAutoencoder``), with 16 latent
channels, trained on single RGB and depth frames with L1 reconstruction, where
the manipulated object's pixels (dilated by 2 px) weigh ``object_weight`` times
more: at 8x spatial compression an unweighted L1 lets 5-pixel objects dissolve
into the table, which the trajectory metric then cannot find.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.configuration_generator import GeneratorTrainConfig
from d2a_bench.generator.data import VideoSet, dilate
from d2a_bench.training_loop import Clocks, cosine_lr, optimizer_step, smoothed

AUTOENCODER_SCHEMA = "d2a-bench/autoencoder/1"


def frame_batch(data: VideoSet, batch: int, rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """``batch`` random RGB frames and as many depth frames, with their object masks.

    Returns:
        frames (2B, 3, H, W) in [0, 1] (depth repeated to 3 channels), mask (2B, 1, H, W) float.
    """
    e = rng.integers(0, data.rgb.shape[0], batch)
    i = rng.integers(0, data.rgb.shape[1], batch)
    rgb = torch.from_numpy(data.rgb[e, i]).permute(0, 3, 1, 2).float() / 255.0
    dep = torch.from_numpy(data.depth[e, i].astype(np.float32))[:, None].expand(-1, 3, -1, -1)
    mask = torch.from_numpy(dilate(data.mask[e, i], 2)).float()[:, None]
    return torch.cat([rgb, dep]), torch.cat([mask, mask])


def load_autoencoder(
    path: Path, expected: AutoencoderConfig | None = None
) -> tuple[FrameAutoencoder, dict[str, Any]]:
    """A trained autoencoder from an autoencoder checkpoint or a generator checkpoint (training or release).

    Args:
        expected: When given, a checkpoint whose autoencoder has another shape is refused.
    """
    from d2a_bench.generator.checkpoint import GENERATOR_SCHEMA

    if not path.is_file():
        raise InvalidArgumentError(f"no autoencoder checkpoint at {path}")
    ckpt = load_checkpoint(path)
    schema = ckpt.get("schema")
    if schema == AUTOENCODER_SCHEMA:
        cfg, weights, state = ckpt["autoencoder_config"], ckpt["model"], ckpt["state"]
    elif schema == GENERATOR_SCHEMA:
        cfg, weights = ckpt["generator_config"]["autoencoder"], ckpt["autoencoder"]
        state = ckpt["state"].get("autoencoder", {})
    else:
        raise InvalidArgumentError(f"{path} is neither a generator nor a generator-autoencoder checkpoint")
    config = AutoencoderConfig.from_dict(cfg)
    if expected is not None and config != expected:
        raise InvalidArgumentError(
            f"{path} holds an autoencoder of another shape ({config}); this generator needs {expected}"
        )
    ae = FrameAutoencoder(config)
    ae.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in weights.items()})
    return ae.eval(), dict(state)


def train_autoencoder(
    data: VideoSet,
    config: AutoencoderConfig,
    train: GeneratorTrainConfig,
    out: Path,
    progress: bool = True,
) -> tuple[FrameAutoencoder, dict[str, Any]]:
    """Trains (or resumes) the autoencoder checkpoint at ``out``; returns it and its log."""
    from dataclasses import asdict

    torch.manual_seed(train.seed)
    ae = FrameAutoencoder(config)
    opt = torch.optim.AdamW(ae.parameters(), lr=train.ae_lr)
    state: dict[str, Any] = {"step": 0, "log": [], "wall_s": 0.0, "complete": False}
    if out.is_file():
        ckpt = load_checkpoint(out)
        if ckpt.get("schema") != AUTOENCODER_SCHEMA or ckpt["autoencoder_config"] != asdict(config):
            raise InvalidArgumentError(
                f"{out} is not an autoencoder of this config; remove it or pick another --out"
            )
        ae.load_state_dict(ckpt["model"])
        opt.load_state_dict(ckpt["optimizer"])
        state = ckpt["state"]
    rng = np.random.default_rng(train.seed + 7919 * state["step"])

    def checkpoint() -> None:
        save_checkpoint(
            out,
            {
                "schema": AUTOENCODER_SCHEMA,
                "autoencoder_config": asdict(config),
                "model": ae.state_dict(),
                "optimizer": opt.state_dict(),
                "state": state,
                "train_seeds": list(data.seeds),
            },
        )

    clocks = Clocks(state)
    bar = tqdm(total=train.ae_steps, initial=state["step"], desc="autoencoder", disable=not progress)
    running = None
    while state["step"] < train.ae_steps:
        x, mask = frame_batch(data, train.ae_batch // 2, rng)
        err = (ae(x) - x).abs()
        loss = (err * (1 + train.object_weight * mask)).mean() / (1 + train.object_weight * mask.mean())
        optimizer_step(opt, loss, cosine_lr(state["step"], train.ae_steps, train.ae_lr, 50))
        state["step"] += 1
        running = smoothed(running, err.mean().item(), keep=0.95)
        bar.update()
        bar.set_postfix(l1=f"{running:.4f}")
        if state["step"] % train.checkpoint_every == 0 or state["step"] == train.ae_steps:
            clocks.stamp(state)
            obj = float((err.detach() * mask).sum() / (3 * mask.sum()).clamp(min=1))
            state["log"].append({"step": state["step"], "l1": running, "object_l1": obj})
            state["complete"] = state["step"] >= train.ae_steps
            checkpoint()
    bar.close()
    if not state["complete"]:
        state["complete"] = True
        checkpoint()
    return ae.eval(), state

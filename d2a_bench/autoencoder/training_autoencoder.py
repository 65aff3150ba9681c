"""Training the frame autoencoder: one loop for the policy's (stage 1 of ``train-policy``) and the
generator's (stage 1 of ``train-generator``), resumable.

L1 reconstruction of single RGB and depth frames (depth repeated to three channels). Where a
caller gives object masks, the object's pixels weigh ``1 + object_weight`` times more: at 4-8x
spatial compression an unweighted L1 lets 5-pixel objects dissolve into the table, which the
trajectory metric then cannot find (the generator's). With ``object_weight = 0`` (the policy's)
the loss is the plain L1 mean, bit for bit the same value and gradient as ``F.l1_loss``.

What differs between the two callers is theirs to give: how frames are drawn (``frames``), where
the checkpoint goes (the policy's stage lives inside the policy checkpoint; the generator's has its
own file, :func:`train_autoencoder`) and what the log shows.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.checkpoint_io import load_checkpoint, save_checkpoint
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.training_loop import cosine_lr, optimizer_step, run_steps

AUTOENCODER_SCHEMA = "d2a-bench/autoencoder/1"
"""A stand-alone autoencoder checkpoint (the generator's stage 1)."""

FrameSampler = Callable[[], tuple[torch.Tensor, torch.Tensor | None]]
"""Draws one batch: frames (B, 3, H, W) in [0, 1] on the training device, and their object masks
(B, 1, H, W) in {0, 1} or None."""


@dataclass(frozen=True)
class AutoencoderSchedule:
    """How long and how fast the autoencoder trains, and how often its run is checkpointed."""

    steps: int
    lr: float
    warmup_steps: int
    checkpoint_every: int
    object_weight: float = 0.0
    """Extra L1 weight on the masked (object) pixels; 0: the plain L1."""


def reconstruction_loss(
    ae: torch.nn.Module, x: torch.Tensor, mask: torch.Tensor | None, object_weight: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """The training loss and the per-pixel absolute error (for figures)."""
    err = (ae(x) - x).abs()
    if mask is None or not object_weight:
        return err.mean(), err
    return (err * (1 + object_weight * mask)).mean() / (1 + object_weight * mask.mean()), err


def fit_autoencoder(
    net: torch.nn.Module,
    opt: torch.optim.Optimizer,
    frames: FrameSampler,
    state: dict[str, Any],
    schedule: AutoencoderSchedule,
    checkpoint: Callable[[], None],
    *,
    progress: bool = True,
    mean: Callable[[torch.Tensor], float] = lambda t: float(t.item()),
    keep: float = 0.0,
    extra: dict[str, Any] | None = None,
    completes_run: bool = True,
) -> float | None:
    """Trains ``net`` (the autoencoder, or it wrapped in DDP) for ``schedule.steps``, resuming at
    ``state["step"]``; the loop itself is ``training_loop.run_steps``.

    Args:
        mean: The shown L1 from a step's (averaged over the processes under DDP).
        keep: Moving-average weight of the shown L1 (0: the step's own).
        extra: Fields added to every log line; the object's L1 of the last batch is added when
            the frames come with masks.
        completes_run: False where the autoencoder is the first stage of a longer run.

    Returns:
        The shown L1 after the last step (None when no step ran).
    """
    last: dict[str, torch.Tensor | None] = {}

    def step() -> float:
        x, mask = frames()
        loss, err = reconstruction_loss(net, x, mask, schedule.object_weight)
        lr = cosine_lr(state["step"], schedule.steps, schedule.lr, schedule.warmup_steps)
        optimizer_step(opt, loss, lr)
        last.update(err=err.detach(), mask=mask)
        return mean(err.mean().detach())

    def fields() -> dict[str, Any]:
        line = dict(extra or {})
        err, mask = last.get("err"), last.get("mask")
        if err is not None and mask is not None:
            line["object_l1"] = float((err * mask).sum() / (3 * mask.sum()).clamp(min=1))
        return line

    return run_steps(
        state,
        schedule.steps,
        step,
        checkpoint,
        desc="autoencoder",
        checkpoint_every=schedule.checkpoint_every,
        progress=progress,
        name="l1",
        keep=keep,
        extra=fields,
        completes_run=completes_run,
    )


def train_autoencoder(
    frames: Callable[[int], FrameSampler],
    config: AutoencoderConfig,
    schedule: AutoencoderSchedule,
    out: Path,
    *,
    seed: int = 0,
    train_seeds: list[int] | None = None,
    progress: bool = True,
    keep: float = 0.95,
) -> tuple[FrameAutoencoder, dict[str, Any]]:
    """Trains (or resumes) the stand-alone autoencoder checkpoint at ``out``; returns it and its state.

    ``frames(step)`` makes the caller's sampler for a run resuming at ``step`` (0 for a new one),
    so that a resumed run draws what it would have drawn."""
    torch.manual_seed(seed)
    ae = FrameAutoencoder(config)
    opt = torch.optim.AdamW(ae.parameters(), lr=schedule.lr)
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

    def checkpoint() -> None:
        save_checkpoint(
            out,
            {
                "schema": AUTOENCODER_SCHEMA,
                "autoencoder_config": asdict(config),
                "model": ae.state_dict(),
                "optimizer": opt.state_dict(),
                "state": state,
                "train_seeds": list(train_seeds or []),
            },
        )

    fit_autoencoder(ae, opt, frames(state["step"]), state, schedule, checkpoint, progress=progress, keep=keep)
    return ae.eval(), state


def autoencoder_from_weights(
    config: dict[str, Any], weights: dict[str, torch.Tensor], expected: AutoencoderConfig | None, source: Path
) -> FrameAutoencoder:
    """A trained autoencoder from its config dict and (possibly float16) weights, in eval mode.

    Raises:
        InvalidArgumentError: when ``expected`` is given and the autoencoder has another shape.
    """
    cfg = AutoencoderConfig.from_dict(config)
    if expected is not None and cfg != expected:
        raise InvalidArgumentError(
            f"{source} holds an autoencoder of another shape ({cfg}); this generator needs {expected}"
        )
    ae = FrameAutoencoder(cfg)
    ae.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in weights.items()})
    return ae.eval()

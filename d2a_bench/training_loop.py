"""What every training loop here does alike: the learning-rate schedule, one optimizer step, the
smoothed loss it shows, and the clocks its checkpoints carry across resumes.

The loops (policy, autoencoder, tiny generator, paper generator) differ in their data, losses and
checkpoints, not in these; keeping them in one place keeps their numerics alike.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from typing import Any

import torch


def cosine_lr(step: int, total: int, base: float, warmup: int) -> float:
    """Linear warm-up, then cosine decay to 0 at ``total``."""
    if step < warmup:
        return base * (step + 1) / warmup
    return base * 0.5 * (1 + math.cos(math.pi * min(1.0, (step - warmup) / max(1, total - warmup))))


def optimizer_step(
    opt: torch.optim.Optimizer,
    loss: torch.Tensor,
    lr: float,
    clip: Iterable[torch.nn.Parameter] | None = None,
) -> None:
    """One step: every group at ``lr``, gradients of ``loss`` (averaged over the processes under
    DDP), clipped to a total norm of 1 over ``clip`` when given."""
    for group in opt.param_groups:
        group["lr"] = lr
    opt.zero_grad()
    loss.backward()
    if clip is not None:
        torch.nn.utils.clip_grad_norm_(clip, 1.0)
    opt.step()


def smoothed(running: float | None, value: float, keep: float = 0.98) -> float:
    """The exponential moving average a progress bar shows (the first value as it is)."""
    return value if running is None else keep * running + (1.0 - keep) * value


class Clocks:
    """Wall and process CPU time of a training run, continued from its state's ``wall_s`` and
    ``cpu_s`` when it resumes (process CPU time compares runs on a shared machine better)."""

    def __init__(self, state: dict[str, Any]) -> None:
        self._wall0 = time.monotonic() - state.get("wall_s", 0.0)
        self._cpu0 = time.process_time() - state.get("cpu_s", 0.0)

    def cpu_s(self) -> float:
        return time.process_time() - self._cpu0

    def stamp(self, state: dict[str, Any]) -> None:
        """Writes the run's totals so far into ``state`` (before it is checkpointed)."""
        state["wall_s"] = time.monotonic() - self._wall0
        state["cpu_s"] = self.cpu_s()

"""What every training loop here does alike: the skeleton of a resumable run (:func:`run_steps`),
the learning-rate schedule, one optimizer step, the smoothed loss it shows, and the clocks its
checkpoints carry across resumes.

The loops (the frame autoencoder, the policy, the tiny generator, the paper generator) differ in
their data, losses, validation and checkpoint contents, which each supplies to :func:`run_steps`;
the step counting, the log, the progress bar, the validation and checkpoint cadence and "extend a
finished run" are here, once, so that they behave alike.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

import torch
from tqdm import tqdm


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


class WeightAverage:
    """An exponential moving average of a model's parameters (float32 copies; buffers are the
    model's own), its decay warmed up as ``min(decay, (1 + n) / (10 + n))`` after step n, so that
    the first steps' random weights fade at once. :meth:`applied` puts the average into the model
    for a while (validation, a release); :meth:`state_dict` is what a checkpoint keeps."""

    def __init__(self, model: torch.nn.Module, decay: float) -> None:
        if not 0.0 < decay < 1.0:
            raise ValueError(f"a weight average's decay is in (0, 1), got {decay}")
        self.decay = decay
        self.shadow = {k: p.detach().float().clone() for k, p in model.named_parameters()}

    @torch.no_grad()
    def update(self, model: torch.nn.Module, step: int) -> None:
        """Folds the model's parameters after optimizer step ``step`` (0-based) into the average."""
        keep = min(self.decay, (1 + step) / (10 + step))
        for k, p in model.named_parameters():
            self.shadow[k].mul_(keep).add_(p.detach().float(), alpha=1.0 - keep)

    @contextmanager
    def applied(self, model: torch.nn.Module) -> Iterator[None]:
        """The model holds the average inside the block and its own weights again after it."""
        params = dict(model.named_parameters())
        own = {k: p.detach().clone() for k, p in params.items()}
        with torch.no_grad():
            for k, p in params.items():
                p.copy_(self.shadow[k])
        try:
            yield
        finally:
            with torch.no_grad():
                for k, p in params.items():
                    p.copy_(own[k])

    def state_dict(self) -> dict[str, torch.Tensor]:
        return dict(self.shadow)

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        if set(state) != set(self.shadow):
            raise ValueError("the weight average belongs to another network")
        self.shadow = {k: v.float().clone() for k, v in state.items()}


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


def run_steps(
    state: dict[str, Any],
    steps: int,
    step: Callable[[], float],
    checkpoint: Callable[[], None],
    *,
    desc: str,
    checkpoint_every: int,
    progress: bool = True,
    validate: Callable[[int], dict[str, float]] | None = None,
    val_every: int = 0,
    name: str = "loss",
    keep: float = 0.98,
    extra: Callable[[], dict[str, Any]] | None = None,
    completes_run: bool = True,
) -> float | None:
    """Runs ``step`` until ``state["step"]`` reaches ``steps``; what every loop here shares.

    Args:
        state: The run's resumable state (``step``, ``log``, ``wall_s``, ``cpu_s``, ``val_cpu_s``
            (the part of ``cpu_s`` spent validating), ``complete``),
            updated in place and written by ``checkpoint``.
        step: One optimizer step; returns the value the bar and the log show (already averaged
            over the processes under DDP).
        checkpoint: Writes the checkpoint (a no-op off rank 0 under DDP).
        checkpoint_every: Steps between checkpoints (and the last step); each is also a log line.
        validate: Figures on held-out data after step ``n`` (None: no validation, e.g. off
            rank 0); called every ``val_every`` steps and at the last, its figures join the log
            line of that step and are printed.
        name: What the shown value is called (``loss``, ``l1``).
        keep: The shown value's moving-average weight (0: the step's own value).
        extra: Fields added to every log line (e.g. the stage, a figure of the last batch).
        completes_run: Whether reaching ``steps`` finishes the run (``state["complete"]``); not
            for the first stage of a two-stage run.

    Returns:
        The shown value after the last step (None when no step ran).
    """
    if completes_run and state.get("complete") and state["step"] < steps:
        state["complete"] = False  # asked for more steps: extend the finished run
    clocks = Clocks(state)
    bar = tqdm(total=steps, initial=state["step"], desc=desc, disable=not progress)
    running: float | None = None
    final_written = False
    while state["step"] < steps:
        running = smoothed(running, step(), keep)
        state["step"] += 1
        n = state["step"]
        bar.update()
        bar.set_postfix({name: f"{running:.4f}"})
        last = n >= steps
        entry: dict[str, Any] = {"step": n, name: running}
        if validate is not None and (last or (val_every and n % val_every == 0)):
            # Measuring is not training: its CPU time is kept apart (``val_cpu_s``), so that a
            # run's cost can be told with and without the learning curve it draws.
            before = time.process_time()
            figures = validate(n)
            state["val_cpu_s"] = state.get("val_cpu_s", 0.0) + time.process_time() - before
            entry |= figures
            bar.write(f"step {n}: " + ", ".join(f"{k} {v:.4f}" for k, v in figures.items()))
        if len(entry) > 2 or n % checkpoint_every == 0 or last:
            times = {"cpu_s": clocks.cpu_s(), "val_cpu_s": state.get("val_cpu_s", 0.0)}
            state["log"].append({**entry, **times, **(extra() if extra else {})})
        if n % checkpoint_every == 0 or last:
            clocks.stamp(state)
            if completes_run:
                state["complete"] = last
            checkpoint()
            final_written = last
    bar.close()
    if not final_written and not (completes_run and state.get("complete")):
        clocks.stamp(state)  # no step ran (resumed at its end): the run is closed
        if completes_run:
            state["complete"] = True
        checkpoint()
    return running

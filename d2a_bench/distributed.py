"""Data-parallel training with torch's own machinery: one process per device under ``torchrun``.

Launched plainly, a training command runs in one process and nothing here
changes it. Launched as ``torchrun --nproc-per-node N -m d2a_bench train-... ``,
every process joins one process group (NCCL between GPUs, gloo between CPU
processes), the trainer wraps its network in ``DistributedDataParallel``, and
every process draws the same global batch from the step-seeded generator and
keeps its own equal slice of it. DDP averages the gradients, so a step is the
step one process would take on the whole batch; rank 0 alone validates and
writes checkpoints.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from datetime import timedelta

import torch
import torch.distributed as dist

from d2a_bench.errors import InvalidArgumentError

DEVICES = ("auto", "cpu", "cuda")
WAIT_LIMIT = timedelta(hours=3)
"""How long a process waits in a collective for the others (rank 0 alone trains stage 1)."""


@dataclass(frozen=True)
class Workers:
    """This process's place among the training processes."""

    rank: int
    world_size: int
    device: torch.device

    @property
    def is_main(self) -> bool:
        """Rank 0: the process that validates, logs and writes."""
        return self.rank == 0

    def share(self, batch: int) -> slice:
        """This process's slice of a global batch of ``batch`` items."""
        if batch % self.world_size:
            raise InvalidArgumentError(
                f"the batch of {batch} does not split evenly over {self.world_size} processes"
            )
        n = batch // self.world_size
        return slice(self.rank * n, (self.rank + 1) * n)

    def barrier(self) -> None:
        if self.world_size > 1:
            dist.barrier()

    def wrap(self, module: torch.nn.Module) -> torch.nn.Module:
        """``module`` in ``DistributedDataParallel`` when there are several processes, else as it is.

        Wrapping broadcasts rank 0's weights, so every process starts alike.
        """
        if self.world_size == 1:
            return module
        from torch.nn.parallel import DistributedDataParallel

        ids = [self.device.index] if self.device.type == "cuda" else None
        return DistributedDataParallel(module, device_ids=ids)

    def mean(self, value: torch.Tensor) -> float:
        """A scalar averaged over the processes (what one process on the whole batch would log)."""
        if self.world_size > 1:
            value = value.clone()
            dist.all_reduce(value)
            value /= self.world_size
        return float(value.item())


def resolve_device(name: str, local_rank: int = 0) -> torch.device:
    """``auto`` is the process's GPU when torch sees one, else the CPU."""
    if name not in DEVICES:
        raise InvalidArgumentError(f"unknown device {name!r}; choose one of {', '.join(DEVICES)}")
    if name == "cuda" and not torch.cuda.is_available():
        raise InvalidArgumentError("--device cuda was asked for, but torch sees no CUDA device")
    if name == "cpu" or (name == "auto" and not torch.cuda.is_available()):
        return torch.device("cpu")
    return torch.device("cuda", local_rank % torch.cuda.device_count())


def launched_rank() -> int:
    """This process's rank as ``torchrun`` set it (0 when launched plainly)."""
    return int(os.environ.get("RANK", "0"))


def start(device: str = "auto") -> Workers:
    """Joins ``torchrun``'s process group when launched by it (WORLD_SIZE > 1); else one process."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = launched_rank()
    dev = resolve_device(device, int(os.environ.get("LOCAL_RANK", "0")))
    if world > 1 and not dist.is_initialized():
        if dev.type == "cuda":
            torch.cuda.set_device(dev)
        # The other ranks wait while rank 0 trains the autoencoder stage or validates: far
        # longer than the default collective timeout (10 min for NCCL).
        dist.init_process_group("nccl" if dev.type == "cuda" else "gloo", timeout=WAIT_LIMIT)
    return Workers(rank, world, dev)


def stop(workers: Workers) -> None:
    """Leaves the process group (a no-op for one process)."""
    if workers.world_size > 1 and dist.is_initialized():
        dist.destroy_process_group()

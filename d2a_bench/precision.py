"""Which floating-point type the networks compute in: bfloat16 only where the hardware has it.

Autocast to bfloat16 is a speed choice, and whether it pays depends on the chip,
not on the model. Measured on the machines this project runs on (README,
"Precision"): on an Intel CPU with AMX the tiny generator's training step runs
about 2x faster under bfloat16 autocast and a sampling pass 3x faster; on an AMD
EPYC with AVX2 only, where PyTorch emulates bfloat16, the same autocast makes the
training step 14x slower and the sampling pass 10x slower. So the choice is made
where the network runs:

- ``auto`` (the default everywhere): bfloat16 autocast where the device computes
  bfloat16 natively (a CPU with AMX or AVX-512 BF16; a CUDA GPU for which
  ``torch.cuda.is_bf16_supported()``), float32 otherwise.
- ``float32`` / ``bfloat16``: forced. A forced bfloat16 on a CPU without native
  support says so once, in one line.

A checkpoint records how it was trained (its config's ``bf16``); that is a
record, never an order for the machine that loads it. What a run actually used
is :meth:`Precision.record`, written into ``results.json`` and model cards.

ARM CPUs: PyTorch exposes no probe here for their bfloat16 extensions, so
``auto`` keeps float32 on them (never slower than the float32 baseline);
``bfloat16`` forces it.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from d2a_bench.errors import InvalidArgumentError

DTYPES = ("auto", "float32", "bfloat16")
"""What ``--dtype`` and ``--method-option dtype=`` accept."""

_WARNED_ENV = "D2A_BENCH_EMULATED_BF16_WARNED"
"""Set once the emulation warning was printed, so that worker processes (which inherit the
environment) do not print it again: the user asked once, and is told once."""

log = logging.getLogger(__name__)

if TYPE_CHECKING:
    import torch


def cpu_capability() -> str:
    """The vector instruction set PyTorch dispatches to on this CPU (``AVX2``, ``AVX512``, ...)."""
    import torch

    return str(torch.backends.cpu.get_cpu_capability())


def _cpu_native_bfloat16() -> bool:
    """Whether this CPU computes bfloat16 natively (AMX tiles or AVX-512 BF16).

    PyTorch's probes are private (``torch.cpu._is_*``); a build without them counts as no.
    """
    return _cpu_bfloat16_unit() != "none"


@functools.cache
def _cpu_bfloat16_unit() -> str:
    """What computes bfloat16 natively on this CPU (``AMX``, ``AVX-512 BF16``), or ``none``:
    ``cpu_capability`` says ``AVX512`` both for an Intel Xeon with AMX and for an AMD EPYC
    with AVX-512 BF16 only, whose bfloat16 speeds differ."""
    import torch

    for name, unit in (("_is_amx_tile_supported", "AMX"), ("_is_avx512_bf16_supported", "AVX-512 BF16")):
        if bool(getattr(torch.cpu, name, lambda: False)()):
            return unit
    return "none"


@functools.cache
def _cpu_model() -> str:
    """The CPU's model name as Linux reports it (empty where it does not)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return " ".join(line.partition(":")[2].split())
    except OSError:
        pass
    return ""


def native_bfloat16(device: torch.device | str) -> bool:
    """Whether ``device`` computes bfloat16 natively (so autocast to it is a speed-up)."""
    import torch

    device = torch.device(device)
    if device.type == "cuda":
        return bool(torch.cuda.is_available() and torch.cuda.is_bf16_supported())
    if device.type == "cpu":
        return _cpu_native_bfloat16()
    return False


def hardware(device: torch.device | str) -> str:
    """What computes on ``device``, in words for records: the CPU's capability or the GPU's name."""
    import torch

    device = torch.device(device)
    if device.type == "cuda" and torch.cuda.is_available():
        return torch.cuda.get_device_name(device)
    model = _cpu_model()
    return f"CPU {cpu_capability()}, bfloat16 unit: {_cpu_bfloat16_unit()}" + (f", {model}" if model else "")


@dataclass(frozen=True)
class Precision:
    """The floating-point type one network runs in on one device, and why."""

    requested: str
    """``auto``, ``float32`` or ``bfloat16``: what was asked."""
    dtype: str
    """``float32`` or ``bfloat16`` (autocast): what runs."""
    device: str
    """Device type (``cpu``, ``cuda``)."""
    native_bfloat16: bool
    """Whether the device computes bfloat16 natively."""
    hardware: str
    """The CPU's capability (``CPU AVX2``) or the GPU's name."""

    @property
    def bfloat16(self) -> bool:
        return self.dtype == "bfloat16"

    def autocast(self) -> Any:
        """A context that runs its block under bfloat16 autocast, or a no-op for float32."""
        import torch

        if not self.bfloat16:
            return contextlib.nullcontext()
        return torch.autocast(self.device, dtype=torch.bfloat16)

    def record(self) -> dict[str, Any]:
        """JSON-ready: what ``results.json``, checkpoints and model cards record."""
        return {
            "dtype": self.dtype,
            "dtype_requested": self.requested,
            "native_bfloat16": self.native_bfloat16,
            "hardware": self.hardware,
        }

    def describe(self) -> str:
        """One line for model cards and logs, e.g. ``float32 (auto; CPU AVX2, no native bfloat16)``."""
        native = "native bfloat16" if self.native_bfloat16 else "no native bfloat16"
        return f"{self.dtype} ({self.requested}; {self.hardware}, {native})"


def check_dtype(choice: str) -> str:
    """``choice`` if it is one of :data:`DTYPES`, else a :class:`InvalidArgumentError`."""
    if choice not in DTYPES:
        raise InvalidArgumentError(f"unknown dtype {choice!r}; choose one of {', '.join(DTYPES)}")
    return choice


def resolve_precision(choice: str, device: torch.device | str) -> Precision:
    """What ``choice`` (:data:`DTYPES`) means on ``device``; warns once about emulated bfloat16."""
    import torch

    check_dtype(choice)
    device = torch.device(device)
    native = native_bfloat16(device)
    dtype = ("bfloat16" if native else "float32") if choice == "auto" else choice
    if dtype == "bfloat16" and not native and not os.environ.get(_WARNED_ENV):
        os.environ[_WARNED_ENV] = "1"
        log.warning(
            "d2a-bench: bfloat16 forced on %s without native bfloat16: it is emulated, often 5-70x "
            "slower than float32 (dtype=auto picks float32 here)",
            hardware(device),
        )
    return Precision(choice, dtype, device.type, native, hardware(device))


def record_sitting(state: dict[str, Any], precision: Precision, earlier_bf16: bool = False) -> bool:
    """Notes in a training run's ``state["precision"]`` what this sitting computes in from its
    first step on; returns whether any sitting of the run trains under bfloat16.

    Args:
        state: The run's resumable state (``step``, and ``precision`` once recorded).
        precision: This sitting's.
        earlier_bf16: For a run resumed from a checkpoint written before these records: its
            config's ``bf16``, the order its earlier steps trained by.
    """
    sittings: list[dict[str, Any]] = state.setdefault("precision", [])
    if not sittings and state["step"] > 0:
        dtype = "bfloat16" if earlier_bf16 else "float32"
        sittings.append({"from_step": 0, "dtype": dtype, "dtype_requested": "the config's bf16"})
    here = {"from_step": state["step"], "cpu_s_before": state.get("cpu_s", 0.0), **precision.record()}
    if sittings and sittings[-1]["from_step"] == state["step"]:
        sittings[-1] = here  # the last sitting stopped before its first step
    else:
        sittings.append(here)
    return any(s["dtype"] == "bfloat16" for s in sittings)


def describe_sittings(sittings: list[dict[str, Any]] | None) -> str:
    """A training run's ``state["precision"]`` in words for its model card, e.g.
    ``float32 (auto) on CPU AVX2 from step 0; bfloat16 (auto) on CPU AVX512 from step 4800``."""
    if not sittings:
        return "not recorded (trained before d2a-bench recorded it)"
    return "; ".join(
        f"{s['dtype']} ({s.get('dtype_requested', '?')}) on {s.get('hardware', 'an unrecorded machine')} "
        f"from step {s['from_step']}"
        + (f" (after {s['cpu_s_before'] / 60:.1f} CPU-min)" if s["from_step"] and "cpu_s_before" in s else "")
        for s in sittings
    )

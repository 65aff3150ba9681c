"""Writing and reading training checkpoints (policy, generator, autoencoder) safely.

A checkpoint is a dict of tensors and plain data (numbers, strings, lists,
dicts), written with ``torch.save``. It is read back with
``torch.load(weights_only=True)``, which unpickles only such values: a file
handed to ``--policy``, ``--method-option checkpoint=`` or ``--autoencoder-from``
can never run code.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import torch

from d2a_bench.errors import CheckpointError


def check_checkpoint_target(path: Path, flag: str = "--out") -> Path:
    """Refuses, before any training, a checkpoint path that cannot be written as a file.

    Raises:
        CheckpointError: if ``path`` is a folder (or is spelt as one, with a trailing slash), or
            if something that is not a folder stands where its folder should be.
    """
    text = str(path)
    path = Path(path)
    if path.is_dir() or text.endswith(("/", "\\")):
        raise CheckpointError(
            f"{flag} {text} is a folder; {flag} names the checkpoint file, e.g. {path / 'model.pt'}"
        )
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise CheckpointError(f"{flag} {text}: {parent} is a file, not a folder")
    return path


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """Writes atomically (a temporary file renamed into place), creating the folder; a write that
    fails leaves neither the temporary file nor a partial checkpoint behind."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        torch.save(payload, tmp)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def load_checkpoint(path: Path) -> dict[str, Any]:
    """The dict a checkpoint file holds, read on the CPU with ``weights_only=True``.

    Raises:
        CheckpointError: if the file is missing or unreadable, holds anything but
            tensors and plain data (a pickle that would run code is refused, not run),
            or is not a dict.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        # torch names the global (class or function) it refused; anything else is a broken file.
        # Its message also suggests weights_only=False, which is what this function never does.
        refused = [line.strip() for line in str(exc).splitlines() if "GLOBAL" in line]
        if not refused:
            raise CheckpointError(f"{path} is not a readable checkpoint (not a torch.save file)") from None
        raise CheckpointError(
            f"{path} holds Python objects other than tensors and plain data, so it is not loaded "
            f"(d2a-bench never runs code from a checkpoint): {refused[0]}"
        ) from None
    except Exception as exc:  # zip, pickle and torch errors alike
        raise CheckpointError(f"{path} is not a readable checkpoint ({exc})") from exc
    if not isinstance(ckpt, dict):
        raise CheckpointError(f"{path} is not a d2a-bench checkpoint (it holds a {type(ckpt).__name__})")
    return ckpt


def half_floats(weights: dict[str, torch.Tensor], keep: tuple[str, ...] = ()) -> dict[str, torch.Tensor]:
    """A state dict for shipping: floating tensors in float16 (``load_state_dict`` casts them back
    to the model's float32), those named in ``keep`` and the rest as they are."""
    return {k: v.half() if v.is_floating_point() and k not in keep else v for k, v in weights.items()}

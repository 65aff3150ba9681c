"""Generator checkpoints, whichever backbone wrote them: the format, reading, resuming, release copies.

Loading one into a pipeline is ``generator.factory.load_generator`` (the one module that knows
both backbones); each backbone's ``pipeline_*`` module builds its own from a checkpoint read here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.autoencoder.training_autoencoder import AUTOENCODER_SCHEMA, autoencoder_from_weights
from d2a_bench.checkpoint_io import half_floats, load_checkpoint, save_checkpoint
from d2a_bench.errors import CheckpointError, InvalidArgumentError
from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.generator.variants import VARIANTS

GENERATOR_SCHEMA = "d2a-bench/generator/1"
SHIPPED_DIR = Path(__file__).resolve().parent / "checkpoints"
"""Shipped generator checkpoints, ``<variant>.pt`` with a model card ``<variant>.md`` beside each."""


class GeneratorCheckpointError(CheckpointError):
    """A generator checkpoint is missing, corrupt, or of another version."""


def resolve_generator(name_or_path: str | Path) -> Path:
    """A variant name names a shipped checkpoint; anything else is a path.

    Raises:
        GeneratorCheckpointError: for a variant name without a shipped checkpoint.
    """
    shipped = SHIPPED_DIR / f"{name_or_path}.pt"
    if "/" not in str(name_or_path) and shipped.is_file():
        return shipped
    if str(name_or_path) in VARIANTS:
        raise GeneratorCheckpointError(
            f"no shipped checkpoint for the '{name_or_path}' variant ({shipped}); train one with "
            f"d2a-bench train-generator --variant {name_or_path} and pass --method-option checkpoint=PATH"
        )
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


def released_weights(ckpt: dict[str, Any]) -> dict[str, Any]:
    """The denoiser weights a checkpoint stands for: the weight average where the run kept one
    (``ema_decay``; what its validation measured and its release ships), else the weights. The
    buffers are the model's (the average keeps parameters only)."""
    if "ema" not in ckpt:
        return dict(ckpt["model"])
    return {k: ckpt["ema"].get(k, v) for k, v in ckpt["model"].items()}


def export_release(checkpoint: Path, release: Path) -> Path:
    """A shippable copy: weights in float16 (loaded back as float32), configs and logs, no optimizer;
    the weight average in place of the weights when the run kept one (``ema_decay``)."""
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
    if "ema" in ckpt:  # trained with a weight average: it is what ships
        keep["state"] = {**keep["state"], "released": "weight average"}
    keep["model"] = half_floats(released_weights(ckpt))
    if "autoencoder" in ckpt:  # a paper-config checkpoint has no autoencoder of its own
        keep["autoencoder"] = half_floats(ckpt["autoencoder"])
    release.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(release, keep)
    return release


def _same_config(ckpt: dict[str, Any], cfg: GeneratorConfig) -> bool:
    # Compared as configs, so that a field added since (at its default) does not count as a change.
    return GeneratorConfig.from_dict(ckpt["generator_config"]) == cfg


def read_resumable(out: Path, cfg: GeneratorConfig) -> dict[str, Any] | None:
    """The checkpoint at ``out`` to resume, None when there is none; refuses one of another config."""
    if not out.is_file():
        return None
    ckpt = load_checkpoint(out)
    if ckpt.get("schema") != GENERATOR_SCHEMA or not _same_config(ckpt, cfg):
        raise InvalidArgumentError(f"{out} was trained with another config or variant; choose a new --out")
    if "optimizer" not in ckpt:
        raise InvalidArgumentError(
            f"{out} is a release checkpoint (no optimizer state) and cannot be resumed"
        )
    return ckpt


def restart_from_release(release: Path, cfg: GeneratorConfig) -> dict[str, Any]:
    """A release made resumable again, for a run whose resumable checkpoint (weights and optimizer)
    is lost: its float16 weights (the weight average, where the run kept one) become the model's in
    float32, the optimizer starts afresh, and the state (step, log, CPU time, precision sittings)
    goes on, the restart noted in ``state["restarts"]`` for the model card.

    Raises:
        InvalidArgumentError: for a checkpoint of another config, or one that is still resumable.
    """
    ckpt = read_checkpoint(release)
    if not _same_config(ckpt, cfg):
        raise InvalidArgumentError(f"{release} was trained with another config or variant than asked")
    if "optimizer" in ckpt:
        raise InvalidArgumentError(f"{release} still has its optimizer state: pass it as --out to resume it")
    state: dict[str, Any] = {k: v for k, v in ckpt["state"].items() if k != "released"}
    state["complete"] = False
    restarts: list[dict[str, Any]] = list(state.get("restarts", []))
    weights = "the weight average" if ckpt["state"].get("released") == "weight average" else "the weights"
    restarts.append({"step": state["step"], "from": release.name, "weights": weights, "optimizer": "fresh"})
    return {**ckpt, "state": state | {"restarts": restarts}}  # load_state_dict casts to float32


def load_autoencoder(
    path: Path, expected: AutoencoderConfig | None = None
) -> tuple[FrameAutoencoder, dict[str, Any]]:
    """A trained frame autoencoder and its training state, from a stand-alone autoencoder checkpoint
    (stage 1 of ``train-generator``) or a generator checkpoint (training or release).

    Args:
        expected: When given, a checkpoint whose autoencoder has another shape is refused.
    """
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
    return autoencoder_from_weights(cfg, weights, expected, path), dict(state)

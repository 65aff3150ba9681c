"""The ``paper`` config's backbone settings: a pretrained CogVideoX(-Fun) folder and how to fine-tune it.

Plain data, no torch at import: :class:`~d2a_bench.generator.configuration_generator.GeneratorConfig`
composes it (and the U-Net's) so that a checkpoint's config reads back without loading either
family's code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from d2a_bench.errors import InvalidArgumentError

if TYPE_CHECKING:
    from d2a_bench.generator.configuration_generator import GeneratorConfig

VAE_SPATIAL = 8
"""CogVideoX's VAE: 8x spatial compression."""
VAE_TEMPORAL = 4
"""... and 4x temporal: latent frame k ends at frame 4k, frame 0's latent first."""


@dataclass(frozen=True)
class CogVideoXConfig:
    """The ``paper`` config's backbone: a pretrained CogVideoX(-Fun) folder and how to fine-tune it."""

    pretrained: str = ""
    """The diffusers folder (``transformer/``, ``vae/``, ``text_encoder/``, ``tokenizer/``,
    ``scheduler/``); empty: ``$D2A_COGVIDEOX_WEIGHTS``. Recorded in checkpoints, which hold only
    the trained parameters on top of it."""
    image_size: int = 320
    """Square frames (the paper: 320x320); a multiple of the VAE's 8 x the patch size 2."""
    lora_rank: int = 0
    """0: fine-tune the whole transformer (the paper); > 0: LoRA adapters of this rank on its
    attention projections (``peft``), the rest frozen, for a single GPU."""
    gradient_checkpointing: bool = True
    weights_dtype: str = "bfloat16"
    """The transformer's weights (and with them gradients and AdamW state) in ``bfloat16`` or
    ``float32``. Per parameter that is 8 or 16 bytes: for the 6.0 B parameters of the paper
    config 48 GB or 96 GB a GPU under data parallelism, so full fine-tuning on 80 GB GPUs needs
    bfloat16 (``benchmarks/bench_paper_config.py``)."""

    @property
    def dtype(self) -> Any:
        import torch

        if self.weights_dtype not in ("bfloat16", "float32"):
            raise InvalidArgumentError("weights_dtype is bfloat16 or float32")
        return torch.bfloat16 if self.weights_dtype == "bfloat16" else torch.float32

    @staticmethod
    def from_dict(data: dict[str, Any]) -> CogVideoXConfig:
        return CogVideoXConfig(**data)

    # What the generator's shared code asks of its backbone (``configuration_generator.Backbone``).

    def check(self, config: GeneratorConfig) -> None:
        if config.spec.control is not None:
            raise InvalidArgumentError(
                f"variant {config.variant!r}: the seed baselines' control maps are for the tiny U-Net"
            )
        if (config.frames - 1) % VAE_TEMPORAL:
            raise InvalidArgumentError("CogVideoX's VAE needs 4k + 1 frames (49, 69, ...)")
        if self.image_size % (2 * VAE_SPATIAL):
            raise InvalidArgumentError("CogVideoX's image size must be a multiple of 16")

    def frame_size(self, config: GeneratorConfig) -> int:
        return self.image_size

    def object_grid(self, config: GeneratorConfig) -> int:
        return self.image_size // VAE_SPATIAL

    def object_frames(self, frames: int) -> int:
        """One time step a latent frame, frame 0's included."""
        return (frames - 1) // VAE_TEMPORAL + 1

    def first_object_frame(self) -> int:
        """CogVideoX's latent frames start with frame 0's: its object features too."""
        return 0

    def window(self, frames: int) -> int:
        """A training sample is the whole video."""
        return frames - 1

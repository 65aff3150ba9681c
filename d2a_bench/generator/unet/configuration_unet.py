"""The ``tiny`` config's backbone settings: the video U-Net trained from scratch (``modeling_unet``).

Plain data, no torch: :class:`~d2a_bench.generator.configuration_generator.GeneratorConfig`
composes it (and the CogVideoX backbone's) so that a checkpoint's config reads back without
loading either family's code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from d2a_bench.errors import InvalidArgumentError

if TYPE_CHECKING:
    from d2a_bench.generator.configuration_generator import GeneratorConfig


@dataclass(frozen=True)
class UNetConfig:
    """The video U-Net of the ``tiny`` config (see ``modeling_unet``)."""

    widths: tuple[int, ...] = (64, 128, 192)
    """Channels at each resolution: the latent's (32x32), then halved each level."""
    blocks: int = 2
    """Residual blocks per level."""
    temporal_levels: tuple[int, ...] = (1, 2)
    """Levels (0 = full resolution) with temporal attention across frames."""
    attention_levels: tuple[int, ...] = (2,)
    """Levels with spatial self-attention and cross-attention to the prompt."""
    heads: int = 4
    temporal_reach: int = 4
    """Temporal attention is local: a frame sees the frames at most this many frames away, and
    the reference frame (so a training window and a whole video see the same neighbourhoods)."""
    train_window: int = 12
    """Consecutive frames a training sample holds (besides the reference frame)."""
    groups: int = 8
    """GroupNorm groups."""
    modalities_along_time: bool = False
    """The paper's layout: RGB and depth frames one after the other along time (twice the frames a
    pass). By default they are stacked as channels of one frame (see ``modeling_unet``)."""

    @staticmethod
    def from_dict(data: dict[str, Any]) -> UNetConfig:
        tuples = ("widths", "temporal_levels", "attention_levels")
        return UNetConfig(**{k: tuple(v) if k in tuples else v for k, v in data.items()})  # type: ignore[arg-type]

    # What the generator's shared code asks of its backbone (``configuration_generator.Backbone``).

    def check(self, config: GeneratorConfig) -> None:
        levels = len(self.widths)
        if not levels or min(self.widths) < 1 or self.blocks < 1:
            raise InvalidArgumentError(
                f"the U-Net needs widths of at least 1 and at least 1 block a level, got widths "
                f"{self.widths} and {self.blocks} blocks"
            )
        if config.autoencoder.latent_size % 2 ** (levels - 1):
            raise InvalidArgumentError(f"the latent size must halve {levels - 1} times for the U-Net")
        if any(not 0 <= lv < levels for lv in (*self.temporal_levels, *self.attention_levels)):
            raise InvalidArgumentError(f"U-Net attention levels must lie in 0 .. {levels - 1}")
        if not 1 <= self.train_window <= config.frames - 1:
            raise InvalidArgumentError(f"the U-Net's train_window must be in 1 .. {config.frames - 1}")

    def frame_size(self, config: GeneratorConfig) -> int:
        return config.autoencoder.image_size

    def object_grid(self, config: GeneratorConfig) -> int:
        return config.autoencoder.latent_size

    def object_frames(self, frames: int) -> int:
        """One time step a generated frame (frames 1 .. N-1)."""
        return frames - 1

    def first_object_frame(self) -> int:
        """The U-Net generates frames 1 .. N-1: its object features start at frame 1."""
        return 1

    def window(self, frames: int) -> int:
        return self.train_window

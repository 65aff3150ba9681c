"""The frame autoencoder's typed configuration."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from d2a_bench.errors import InvalidArgumentError

DECODERS = ("upsample", "subpixel")


@dataclass(frozen=True)
class AutoencoderConfig:
    """A convolutional frame autoencoder shared by RGB and (3-channel) depth frames."""

    image_size: int = 128
    latent_channels: int = 8
    widths: tuple[int, ...] = (24, 48, 64)
    """Channels of the stride-2 stages; the latent is image_size / 2**len(widths) wide."""
    decoder: str = "upsample"
    """How the decoder's last stage reaches full resolution: ``upsample`` (nearest-neighbour
    upsampling, then a convolution at full resolution, like every other stage) or ``subpixel``
    (a convolution at half resolution predicting each 2x2 block of pixels, then a pixel shuffle;
    Shi et al. 2016). The full-resolution convolution is most of the decoder's multiply-adds
    (for the generator's autoencoder 316 M of 470 M a frame), and a generated video is decoded
    frame by frame after every sampling: ``subpixel`` costs 181 M."""

    def __post_init__(self) -> None:
        if self.decoder not in DECODERS:
            choices = ", ".join(DECODERS)
            raise InvalidArgumentError(f"unknown decoder {self.decoder!r}; choose one of {choices}")

    @property
    def latent_size(self) -> int:
        return self.image_size // 2 ** len(self.widths)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> AutoencoderConfig:
        """From ``asdict`` output, also after a round trip through JSON (widths as a list), also of
        checkpoints from before ``decoder`` (theirs upsample)."""
        return AutoencoderConfig(**{**data, "widths": tuple(data["widths"])})

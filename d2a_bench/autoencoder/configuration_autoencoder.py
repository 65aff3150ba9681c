"""The frame autoencoder's typed configuration."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class AutoencoderConfig:
    """A convolutional frame autoencoder shared by RGB and (3-channel) depth frames."""

    image_size: int = 128
    latent_channels: int = 8
    widths: tuple[int, ...] = (24, 48, 64)
    """Channels of the stride-2 stages; the latent is image_size / 2**len(widths) wide."""

    @property
    def latent_size(self) -> int:
        return self.image_size // 2 ** len(self.widths)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> AutoencoderConfig:
        """From ``asdict`` output, also after a round trip through JSON (widths as a list)."""
        return AutoencoderConfig(**{**data, "widths": tuple(data["widths"])})

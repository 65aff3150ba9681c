"""The frame autoencoder: 128x128 frames to a 16x16 latent grid and back."""

from __future__ import annotations

import torch
from torch import nn

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig


def _block(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1), nn.GroupNorm(8, cout), nn.SiLU())


class FrameAutoencoder(nn.Module):
    """A deterministic convolutional autoencoder for RGB or 3-channel depth frames.

    ``encode``: (B, 3, H, W) in [0, 1] -> (B, C, H/8, W/8); ``decode`` inverts it.
    """

    def __init__(self, config: AutoencoderConfig) -> None:
        super().__init__()
        self.config = config
        layers: list[nn.Module] = []
        cin = 3
        # One strided convolution per stage and one more at the latent
        # resolution: the policy encodes every frame of every clip, so the
        # encoder must stay cheap on a CPU (about 30 M multiply-adds a frame).
        for width in config.widths:
            layers.append(_block(cin, width, 2))
            cin = width
        layers += [_block(cin, cin, 1), nn.Conv2d(cin, config.latent_channels, 1)]
        self.encoder = nn.Sequential(*layers)
        dec: list[nn.Module] = [nn.Conv2d(config.latent_channels, cin, 3, 1, 1), nn.SiLU()]
        stages = list(reversed(config.widths))
        if config.decoder == "subpixel":
            stages = stages[:-1]  # the last one is the pixel shuffle below
        for width in stages:
            dec += [nn.Upsample(scale_factor=2, mode="nearest"), _block(cin, width, 1)]
            cin = width
        if config.decoder == "subpixel":
            dec += [nn.Conv2d(cin, 3 * 4, 3, 1, 1), nn.PixelShuffle(2)]
        else:
            dec.append(nn.Conv2d(cin, 3, 3, 1, 1))
        self.decoder = nn.Sequential(*dec)

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        return self.encoder(x * 2 - 1)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        return (self.decoder(z) + 1) / 2

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(x))

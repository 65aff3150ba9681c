"""Ground-truth video made imperfect the ways generated video is: what a judge must survive.

A judge (the policy that regresses joints) is used on generated video, which is blurrier and
noisier than the simulator's render. Each degradation here turns the ground-truth video of a
case into one a good generator could plausibly make, so that the judge's own share of a
generator's failures can be measured (``oracle --method-option degrade=KIND``):

- ``autoencoder``: every RGB and depth frame through the shipped generator's frame autoencoder
  and back (``d2a_bench/generator/checkpoints/full.pt``, or another generator checkpoint's): the
  best any generator diffusing in that latent space can do.
- ``blur``: a Gaussian blur of ``BLUR_SIGMA_PX`` on RGB and depth.
- ``noise``: Gaussian noise, ``NOISE_RGB`` grey levels on RGB and ``NOISE_DEPTH_M`` on depth,
  from a generator seeded by the video itself (the same video, the same noise).
- ``hold``: every ``HOLD_EVERY``-th frame dropped and the previous one held in its place (a
  generator that stalls for a frame), frame 0 kept.

Frame 0 stays the case's own (every method is given it), so a degradation changes only what a
generator would make.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np
import torch
import torch.nn.functional as F

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.video import Video

BLUR_SIGMA_PX = 1.0
NOISE_RGB = 8.0
"""Standard deviation of the RGB noise [grey levels of 255]."""
NOISE_DEPTH_M = 0.005
HOLD_EVERY = 6


def _gaussian_blur(frames: torch.Tensor, sigma: float) -> torch.Tensor:
    """(N, C, H, W) float -> the same blurred, separable kernel of radius 3 sigma, edges replicated."""
    radius = max(1, round(3 * sigma))
    x = torch.arange(-radius, radius + 1, dtype=torch.float32)
    kernel = torch.exp(-0.5 * (x / sigma) ** 2)
    kernel = kernel / kernel.sum()
    c = frames.shape[1]
    out = F.pad(frames, (radius, radius, radius, radius), mode="replicate")
    out = F.conv2d(out, kernel.view(1, 1, 1, -1).expand(c, 1, 1, -1), groups=c)
    return F.conv2d(out, kernel.view(1, 1, -1, 1).expand(c, 1, -1, 1), groups=c)


def blur(video: Video, sigma: float = BLUR_SIGMA_PX) -> Video:
    rgb = torch.from_numpy(video.rgb).permute(0, 3, 1, 2).float()
    out = _gaussian_blur(rgb, sigma).round().clamp(0, 255).byte().permute(0, 2, 3, 1).numpy()
    depth = None
    if video.depth_m is not None:
        d = torch.from_numpy(np.asarray(video.depth_m, np.float32))[:, None]
        depth = _gaussian_blur(d, sigma)[:, 0].numpy()
    return _keep_first(video, Video(rgb=out, depth_m=depth))


def noise(video: Video) -> Video:
    rng = np.random.default_rng(zlib.crc32(video.rgb[-1].tobytes()))
    rgb = np.clip(video.rgb + rng.normal(0.0, NOISE_RGB, video.rgb.shape), 0, 255).round().astype(np.uint8)
    depth = None
    if video.depth_m is not None:
        depth = (video.depth_m + rng.normal(0.0, NOISE_DEPTH_M, video.depth_m.shape)).astype(np.float32)
    return _keep_first(video, Video(rgb=rgb, depth_m=depth))


def hold(video: Video, every: int = HOLD_EVERY) -> Video:
    index = np.arange(len(video.rgb))
    dropped = index[every::every]
    index[dropped] = dropped - 1
    depth = None if video.depth_m is None else video.depth_m[index]
    return Video(rgb=video.rgb[index], depth_m=depth)


def autoencoder_round_trip(video: Video, autoencoder: torch.nn.Module, near: float, far: float) -> Video:
    """Every frame through ``autoencoder`` (a ``FrameAutoencoder``) and back; depth as relative
    depth in [near, far] repeated to three channels, decoded as the mean of the three (as the
    generator does)."""
    with torch.no_grad():
        rgb = torch.from_numpy(video.rgb).permute(0, 3, 1, 2).float() / 255.0
        out = autoencoder(rgb).clamp(0, 1)
        rgb_u8 = (out.permute(0, 2, 3, 1).numpy() * 255 + 0.5).astype(np.uint8)
        depth = None
        if video.depth_m is not None:
            rel = np.clip((video.depth_m - near) / (far - near), 0.0, 1.0).astype(np.float32)
            d = torch.from_numpy(rel)[:, None].expand(-1, 3, -1, -1)
            rel_out = autoencoder(d).clamp(0, 1).mean(1).numpy()
            depth = (near + rel_out * (far - near)).astype(np.float32)
    return _keep_first(video, Video(rgb=rgb_u8, depth_m=depth))


def _keep_first(original: Video, degraded: Video) -> Video:
    rgb = degraded.rgb.copy()
    rgb[0] = original.rgb[0]
    depth = degraded.depth_m
    if depth is not None and original.depth_m is not None:
        depth = depth.copy()
        depth[0] = original.depth_m[0]
    return Video(rgb=rgb, depth_m=depth)


def _round_trip(generator: str | None = None) -> Callable[[Video], Video]:
    """A generator's autoencoder (default the shipped ``full.pt``'s), with the depth range that
    generator encodes."""
    from d2a_bench.autoencoder.training_autoencoder import autoencoder_from_weights
    from d2a_bench.generator.checkpoint import SHIPPED_DIR, read_checkpoint, resolve_generator
    from d2a_bench.generator.configuration_generator import GeneratorConfig

    path = SHIPPED_DIR / "full.pt" if generator is None else resolve_generator(generator)
    ckpt = read_checkpoint(path)  # read once: its config and its autoencoder
    config = GeneratorConfig.from_dict(ckpt["generator_config"])
    ae = autoencoder_from_weights(ckpt["generator_config"]["autoencoder"], ckpt["autoencoder"], None, path)
    return lambda video: autoencoder_round_trip(video, ae, config.depth_near_m, config.depth_far_m)


DEGRADATIONS: dict[str, str] = {
    "none": "as rendered",
    "autoencoder": "through the generator's autoencoder",
    "blur": f"blurred (Gaussian, {BLUR_SIGMA_PX:g} px)",
    "noise": f"with noise ({NOISE_RGB:g} grey levels, {NOISE_DEPTH_M * 1000:g} mm)",
    "hold": f"every {HOLD_EVERY}th frame held",
}
"""Each degradation and how a result table describes it."""


def degrader(kind: str, generator: str | None = None) -> Callable[[Video], Video]:
    """The function that degrades a video the way ``kind`` (one of :data:`DEGRADATIONS`) says;
    the autoencoder (``generator``'s, default the shipped one) is loaded once, here."""
    if kind not in DEGRADATIONS:
        raise InvalidArgumentError(f"unknown degradation {kind!r}; choose one of {', '.join(DEGRADATIONS)}")
    if kind == "autoencoder":
        return _round_trip(generator)
    simple: dict[str, Callable[[Video], Video]] = {
        "none": lambda video: video,
        "blur": blur,
        "noise": noise,
        "hold": hold,
    }
    return simple[kind]

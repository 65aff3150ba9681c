"""From a case to a video with a trained generator: encode the conditions, sample, decode.

Sampling uses diffusers' DPM-Solver++ (``DPMSolverMultistepScheduler``) with
the training noise schedule and ``config.sample_steps`` steps, every frame at
once. Frame 0 of the output is the case's own first frame (RGB and depth), as
every method is given it; frames 1 .. N-1 are generated. The denoiser and the
frame decoder run under bfloat16 autocast where the pipeline's precision says so
(``dtype``: ``auto`` takes bfloat16 only where the device computes it natively,
see ``d2a_bench.precision``); the encoder of the conditions always runs in float32.
Decoding in bfloat16 on AMX: 0.34x the CPU time of float32 for the subpixel decoder,
frames within 2 levels of 255 of float32's (mean 0.22; issue 28).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.conditioning.case import Case
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.checkpoint import released_weights
from d2a_bench.generator.conditioning import Conditions, case_conditions, object_encoder
from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.generator.text_encoder import TextEncoder, get_text_encoder
from d2a_bench.generator.unet.modeling_unet import Draw2ActUNet
from d2a_bench.precision import resolve_precision
from d2a_bench.video import Video


def noise_schedule(config: GeneratorConfig) -> dict[str, Any]:
    """The scheduler arguments training and sampling share."""
    return {
        "num_train_timesteps": config.train_timesteps,
        "beta_schedule": config.beta_schedule,
        "prediction_type": "sample",
    }


def sampler(config: GeneratorConfig) -> Any:
    from diffusers import DPMSolverMultistepScheduler

    return DPMSolverMultistepScheduler(**noise_schedule(config), algorithm_type="dpmsolver++")


Denoiser = Draw2ActUNet
"""The tiny config's denoiser (the paper config's is ``modeling_cogvideox.Draw2ActCogVideoX``)."""


def build_denoiser(config: GeneratorConfig, text_dim: int) -> Denoiser:
    """The tiny config's U-Net, untrained (the paper config builds on a pretrained folder instead:
    ``cogvideox.pipeline_cogvideox.build_model``)."""
    if config.backbone != "unet":
        raise InvalidArgumentError(f"the {config.backbone} backbone is built from pretrained weights")
    return Draw2ActUNet(config, text_dim)


def initial_noise(shape: tuple[int, ...], sharing: float, generator: torch.Generator) -> torch.Tensor:
    """Unit Gaussian noise (B, M, C, T, h, w) whose variance is ``sharing`` common to all frames."""
    own = torch.randn(shape, generator=generator)
    if not sharing:
        return own
    common = torch.randn((*shape[:3], 1, *shape[4:]), generator=generator)
    return (1 - sharing) ** 0.5 * own + sharing**0.5 * common


def image_tensor(image: NDArray[np.uint8]) -> torch.Tensor:
    """(H, W, 3) uint8 -> (1, 3, H, W) in [0, 1]."""
    return torch.from_numpy(np.array(image, copy=True)).permute(2, 0, 1).float()[None] / 255.0


class Draw2ActPipeline:
    """A trained generator ready to make videos; build it with ``generator.factory.load_generator``."""

    def __init__(
        self,
        config: GeneratorConfig,
        autoencoder: FrameAutoencoder,
        model: Denoiser,
        text: TextEncoder,
        dtype: str = "auto",
    ) -> None:
        self.config = config
        self.autoencoder = autoencoder.eval()
        self.model = model.eval()
        self.text = text
        self.objects = object_encoder(config) if config.spec.object_features else None
        self.dtype = dtype
        """What was asked for the denoiser (``d2a_bench.precision.DTYPES``)."""
        self.precision = resolve_precision(dtype, self.device)
        """What the denoiser computes in on its device (resolved again by :meth:`to`)."""

    @property
    def device(self) -> torch.device:
        """Where the networks are; conditions and outputs stay on the CPU."""
        return next(self.model.parameters()).device

    def to(self, device: torch.device | str) -> Draw2ActPipeline:
        """Moves the networks (conditions and outputs stay on the CPU)."""
        self.model.to(device)
        self.autoencoder.to(device)
        self.precision = resolve_precision(self.dtype, self.device)
        return self

    @staticmethod
    def text_encoder(config: GeneratorConfig) -> TextEncoder:
        return get_text_encoder(config.text_encoder, config.text_dim)

    def _stats(self, modality: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-channel latent mean and std of a modality (0 RGB, 1 depth), shaped (1, C, 1, 1)."""
        mean, std = self.model.latent_mean[modality].cpu(), self.model.latent_std[modality].cpu()
        return mean[None, :, None, None], std[None, :, None, None]

    def _normalised(self, z: torch.Tensor, modality: int) -> torch.Tensor:
        mean, std = self._stats(modality)
        return (z - mean) / std

    def condition_tensors(
        self, conditions: list[Conditions], dense_objects: bool = True
    ) -> dict[str, torch.Tensor | None]:
        """The denoiser's conditioning inputs for a batch of cases (normalised reference latent etc.);
        ``dense_objects=False`` leaves ``objects`` None (a trainer renders them per batch from the
        conditions' ``object_track``)."""
        model = self.model
        refs = torch.cat([image_tensor(c.reference) for c in conditions])
        firsts = [torch.cat([image_tensor(c.first_rgb) for c in conditions])]
        if model.modalities > 1:
            firsts.append(
                torch.stack([torch.from_numpy(c.first_depth) for c in conditions])[:, None].expand(
                    -1, 3, -1, -1
                )
            )
        with torch.no_grad():
            z = self.autoencoder.encode(refs.to(self.device)).cpu()
            zf = [self.autoencoder.encode(x.to(self.device)).cpu() for x in firsts]
        base = torch.stack([self._normalised(f, k) for k, f in enumerate(zf)], 1)
        prompts = [self.text.encode(c.prompt) for c in conditions]
        objects = None
        if self.config.spec.object_features and dense_objects:
            objects = torch.from_numpy(np.stack([c.object_features for c in conditions]))  # type: ignore[misc]
        return {
            "reference": self._normalised(z, 0),  # the reference image is an RGB frame
            "text": torch.from_numpy(np.stack([p.features for p in prompts])),
            "text_valid": torch.from_numpy(np.stack([p.valid for p in prompts])),
            "objects": objects,
            "base": base,
            "control": self._control(conditions, base),
        }

    def _control(self, conditions: list[Conditions], base: torch.Tensor) -> torch.Tensor | None:
        """(B, channels, N - 1, g, g) the variant's control maps; ``entity``: the heat map times
        the entity's features (the first frame's normalised RGB latents averaged over the object's
        cells, DragAnything's pooled entity representation), then the heat map."""
        kind = self.config.spec.control
        if kind is None:
            return None
        maps = torch.from_numpy(np.stack([c.control for c in conditions]))  # type: ignore[misc]
        if kind != "entity":
            return maps
        cells = torch.from_numpy(np.stack([c.mask_cells for c in conditions]))  # type: ignore[misc]
        entity = (base[:, 0] * cells[:, None]).sum((2, 3)) / cells.sum((1, 2)).clamp_min(1e-6)[:, None]
        return torch.cat([maps * entity[:, :, None, None, None], maps], 1)

    @torch.no_grad()
    def sample_latents(
        self, cond: dict[str, torch.Tensor | None], generator: torch.Generator
    ) -> torch.Tensor:
        """(B, M, C, T, h, w) normalised clean latents sampled for the conditions."""
        cfg = self.config
        ref = cond["reference"]
        assert ref is not None
        b = ref.shape[0]
        size = cfg.autoencoder.latent_size
        shape = (b, self.model.modalities, cfg.autoencoder.latent_channels, cfg.frames - 1, size, size)
        # CPU noise: the same on every device.
        x = initial_noise(shape, cfg.noise_sharing, generator).to(self.device)
        c = {k: None if v is None else v.to(self.device) for k, v in cond.items()}
        scheduler = sampler(cfg)
        scheduler.set_timesteps(cfg.sample_steps, device=self.device)
        for t in scheduler.timesteps:
            with self.precision.autocast():
                pred = self.model(
                    x,
                    t.expand(b),
                    c["reference"],
                    c["text"],
                    c["text_valid"],
                    c["objects"],
                    c["base"],
                    control=c["control"],
                )
            x = scheduler.step(pred.float(), t, x).prev_sample
        return x.cpu()

    @torch.no_grad()
    def decode_video(self, latents: torch.Tensor, case: Case) -> Video:
        """Normalised latents (M, C, T, h, w) of one case -> its video, frame 0 from the case."""
        cfg = self.config
        frames = []
        for k in range(latents.shape[0]):
            mean, std = self._stats(k)
            z = latents[k].transpose(0, 1) * std + mean
            # channels_last: the same float32 numbers (within 3e-6) at 0.63x the CPU time of the
            # contiguous layout on 48 frames, one thread (benchmarks/bench_unet_speed.py, "decode").
            z = z.to(self.device).contiguous(memory_format=torch.channels_last)
            with self.precision.autocast():
                decoded = self.autoencoder.decode(z)
            frames.append(decoded.float().clamp(0, 1).cpu())
        rgb = (frames[0].permute(0, 2, 3, 1).numpy() * 255 + 0.5).astype(np.uint8)
        rgb = np.concatenate([case.first_rgb[None], rgb])
        depth = None
        if len(frames) > 1:
            rel = frames[1].mean(1).numpy()
            depth_m = cfg.depth_near_m + rel * (cfg.depth_far_m - cfg.depth_near_m)
            depth = np.concatenate([case.first_depth_m[None], depth_m]).astype(np.float32)
        return Video(rgb=rgb, depth_m=depth)

    def generate(self, case: Case, seed: int = 0) -> Video:
        """One video for ``case``; ``seed`` fixes the sampler's noise."""
        cond = self.condition_tensors([case_conditions(case, self.config, self.objects)])
        latents = self.sample_latents(cond, torch.Generator().manual_seed(seed))
        return self.decode_video(latents[0], case)


def from_checkpoint(ckpt: dict[str, Any], config: GeneratorConfig, dtype: str = "auto") -> Draw2ActPipeline:
    """The pipeline of a tiny-config checkpoint (read by ``generator.checkpoint.read_checkpoint``):
    its U-Net and frame autoencoder, float16 release weights loaded back as float32. A training
    checkpoint that keeps a weight average generates with the average, as its release would."""
    text = Draw2ActPipeline.text_encoder(config)
    model = build_denoiser(config, text.dim)
    model.load_state_dict({k: v.float() for k, v in released_weights(ckpt).items()})
    ae = FrameAutoencoder(config.autoencoder)
    ae.load_state_dict({k: v.float() for k, v in ckpt["autoencoder"].items()})
    return Draw2ActPipeline(config, ae, model, text, dtype)

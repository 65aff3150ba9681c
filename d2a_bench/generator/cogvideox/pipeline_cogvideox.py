"""The paper config end to end: a pretrained CogVideoX folder, the paper's changes, videos for cases.

The folder is what diffusers' ``save_pretrained`` writes for a CogVideoX
pipeline (and what CogVideoX-Fun releases): ``transformer/``, ``vae/``,
``text_encoder/`` (T5), ``tokenizer/``, ``scheduler/``. It is read with
``from_pretrained(..., local_files_only=True)``: nothing is ever downloaded.

Latents follow diffusers' CogVideoX pipelines: the VAE's latent, multiplied by
its ``scaling_factor`` (divided, for checkpoints whose config sets
``invert_scale_latents``), frames before channels. Depth is encoded as a grey
video (relative depth in [0, 1] on all three channels) by the same VAE and
decoded as the mean of the three. Sampling runs the folder's scheduler
(CogVideoX's DDIM or DPM) for ``config.sample_steps`` steps; frame 0 of the
output is the case's own first frame, as every method is given it.
"""

from __future__ import annotations

import inspect
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from d2a_bench.conditioning.case import Case
from d2a_bench.errors import CheckpointError, MissingExtraError
from d2a_bench.generator.checkpoint import GeneratorCheckpointError
from d2a_bench.generator.cogvideox.modeling_cogvideox import (
    Draw2ActCogVideoX,
    load_trained,
    transformer_config,
)
from d2a_bench.generator.conditioning import Conditions, case_conditions, object_encoder
from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.precision import resolve_precision
from d2a_bench.video import Video

WEIGHTS_ENV = "D2A_COGVIDEOX_WEIGHTS"
PARTS = {
    "transformer": "config.json",
    "vae": "config.json",
    "text_encoder": "config.json",
    "tokenizer": "",
    "scheduler": "scheduler_config.json",
}
"""The folder's parts and the file each must hold."""


class PretrainedWeightsError(CheckpointError):
    """The pretrained CogVideoX folder is not given, not there, or lacks a part."""


def pretrained_folder(path: str | Path | None = None) -> Path:
    """The pretrained folder: ``path``, else ``$D2A_COGVIDEOX_WEIGHTS``; checked part by part."""
    chosen = str(path) if path else os.environ.get(WEIGHTS_ENV, "")
    expected = ", ".join(f"{part}/{file}".rstrip("/") for part, file in PARTS.items())
    if not chosen:
        raise PretrainedWeightsError(
            f"--config paper needs a pretrained CogVideoX(-Fun) folder: pass --pretrained DIR or set "
            f"{WEIGHTS_ENV}; it holds {expected} (e.g. CogVideoX-Fun-V1.1-5b-InP as released, or any "
            "CogVideoX pipeline saved with save_pretrained)"
        )
    root = Path(chosen).expanduser()
    if not root.is_dir():
        raise PretrainedWeightsError(
            f"{root}: no such folder (the pretrained CogVideoX; it holds {expected})"
        )
    missing = [
        f"{part}/{file}".rstrip("/") for part, file in PARTS.items() if not (root / part / file).exists()
    ]
    if missing:
        raise PretrainedWeightsError(
            f"{root} lacks {', '.join(missing)}; a CogVideoX folder holds {expected}"
        )
    return root


def _diffusers_class(folder: Path, config_file: str) -> Any:
    import diffusers

    name = json.loads((folder / config_file).read_text()).get("_class_name", "")
    cls = getattr(diffusers, name, None)
    if cls is None:
        raise PretrainedWeightsError(f"{folder / config_file}: unknown diffusers class {name!r}")
    return cls


@dataclass(eq=False)
class PretrainedParts:
    """What the folder holds, loaded."""

    folder: Path
    transformer: Any
    vae: Any
    text_encoder: Any
    tokenizer: Any
    scheduler_class: Any
    scheduler_config: dict[str, Any]

    def scheduler(self) -> Any:
        """A fresh scheduler of the folder's kind and settings."""
        return self.scheduler_class.from_config(self.scheduler_config)

    @property
    def prediction_type(self) -> str:
        return str(self.scheduler_config.get("prediction_type", "epsilon"))

    @property
    def latent_scale(self) -> float:
        """What a VAE latent is multiplied by before the transformer sees it."""
        cfg = self.vae.config
        return 1.0 / cfg.scaling_factor if getattr(cfg, "invert_scale_latents", False) else cfg.scaling_factor


def load_pretrained(folder: str | Path | None = None, dtype: torch.dtype = torch.float32) -> PretrainedParts:
    """Every part of a pretrained CogVideoX folder, on the CPU (see :func:`pretrained_folder`);
    the transformer and T5 in ``dtype``."""
    root = pretrained_folder(folder)
    try:
        from transformers import AutoTokenizer, T5EncoderModel
    except ImportError as exc:
        raise MissingExtraError(
            "--config paper needs transformers for the checkpoint's T5: pip install 'd2a-bench[paper]'"
        ) from exc
    from diffusers import AutoencoderKLCogVideoX, CogVideoXTransformer3DModel

    local = {"local_files_only": True}
    transformer = CogVideoXTransformer3DModel.from_pretrained(
        root / "transformer", torch_dtype=dtype, **local
    )
    # The VAE stays in float32: it is small beside the transformer, frozen, and its decoder's
    # precision is what the scores see.
    vae = AutoencoderKLCogVideoX.from_pretrained(root / "vae", **local)
    text_encoder: Any = T5EncoderModel.from_pretrained(root / "text_encoder", local_files_only=True)
    text_encoder = text_encoder.to(dtype)
    tokenizer = AutoTokenizer.from_pretrained(root / "tokenizer", local_files_only=True)
    scheduler_class = _diffusers_class(root / "scheduler", "scheduler_config.json")
    scheduler_config = dict(scheduler_class.load_config(root / "scheduler"))
    return PretrainedParts(
        root,
        transformer,
        vae.requires_grad_(False).eval(),
        text_encoder.requires_grad_(False).eval(),
        tokenizer,
        scheduler_class,
        scheduler_config,
    )


def add_lora(model: Draw2ActCogVideoX, rank: int) -> None:
    """LoRA adapters of ``rank`` on the transformer's attention projections (``peft``); the
    transformer's own weights freeze, the fusion blocks and object projection stay trained."""
    try:
        from peft import LoraConfig
    except ImportError as exc:
        raise MissingExtraError("LoRA needs peft: pip install 'd2a-bench[paper]'") from exc
    model.transformer.requires_grad_(False)
    lora = LoraConfig(
        r=rank, lora_alpha=rank, init_lora_weights=True, target_modules=["to_q", "to_k", "to_v", "to_out.0"]
    )
    model.transformer.add_adapter(lora)


def build_model(config: GeneratorConfig, parts: PretrainedParts) -> Draw2ActCogVideoX:
    """The paper's denoiser on the folder's transformer (LoRA added when the config asks)."""
    assert config.cogvideox is not None
    model = Draw2ActCogVideoX(parts.transformer, config.spec, config.object_dim)
    if config.cogvideox.lora_rank:
        add_lora(model, config.cogvideox.lora_rank)
    return model


def image_video(frames: NDArray[Any]) -> torch.Tensor:
    """(F, H, W, 3) uint8 -> (1, 3, F, H, W) in [-1, 1], the VAE's input."""
    x = torch.from_numpy(np.array(frames, dtype=np.float32)) / 127.5 - 1.0
    return x.permute(3, 0, 1, 2)[None]


def depth_video(rel: NDArray[np.floating]) -> torch.Tensor:
    """(F, H, W) relative depth in [0, 1] -> (1, 3, F, H, W) grey video in [-1, 1]."""
    x = torch.from_numpy(np.ascontiguousarray(rel, dtype=np.float32)) * 2.0 - 1.0
    return x[None, None].expand(-1, 3, -1, -1, -1)


class CogVideoXDraw2ActPipeline:
    """A paper-config generator ready to make videos (``generator.factory.load_generator``)."""

    def __init__(
        self, config: GeneratorConfig, parts: PretrainedParts, model: Draw2ActCogVideoX, dtype: str = "auto"
    ) -> None:
        self.config = config
        self.parts = parts
        self.model = model
        self.objects = object_encoder(config) if config.spec.object_features else None
        self.dtype = dtype
        """What was asked for the transformer's autocast (``d2a_bench.precision.DTYPES``); its
        weights' own dtype is ``CogVideoXConfig.weights_dtype``, a memory choice."""
        self.precision = resolve_precision(dtype, self.device)

    @property
    def device(self) -> torch.device:
        return next(self.model.parameters()).device

    def to(self, device: torch.device | str) -> CogVideoXDraw2ActPipeline:
        for module in (self.model, self.parts.vae, self.parts.text_encoder):
            module.to(device)
        self.precision = resolve_precision(self.dtype, self.device)
        return self

    @torch.no_grad()
    def encode(self, video: torch.Tensor) -> torch.Tensor:
        """(B, 3, F, H, W) in [-1, 1] -> (B, F', C, h, w) scaled latents (the posterior's mode)."""
        vae = self.parts.vae
        z = vae.encode(video.to(self.device, vae.dtype)).latent_dist.mode()
        return (z * self.parts.latent_scale).permute(0, 2, 1, 3, 4).float()

    @torch.no_grad()
    def decode(self, latents: torch.Tensor) -> torch.Tensor:
        """(B, F', C, h, w) scaled latents -> (B, 3, F, H, W) in [0, 1]."""
        vae = self.parts.vae
        z = (latents / self.parts.latent_scale).permute(0, 2, 1, 3, 4).to(vae.dtype)
        return ((vae.decode(z).sample.float() + 1.0) / 2.0).clamp(0, 1)

    @torch.no_grad()
    def encode_prompts(self, prompts: list[str]) -> torch.Tensor:
        """(B, L, text_embed_dim) T5 features, L the transformer's ``max_text_seq_length`` (padded as
        CogVideoX's pipelines pad: the pad tokens' features included)."""
        length = self.model.transformer.config.max_text_seq_length
        ids = self.parts.tokenizer(
            prompts, padding="max_length", max_length=length, truncation=True, return_tensors="pt"
        ).input_ids
        return self.parts.text_encoder(ids.to(self.device))[0].float()

    def encode_videos(self, rgb: NDArray[np.uint8], depth: NDArray[np.floating] | None) -> torch.Tensor:
        """One episode's (F, H, W, 3) RGB [and (F, H, W) relative depth] -> (1, M, F', C, h, w)."""
        zs = [self.encode(image_video(rgb))]
        if self.model.modalities > 1:
            assert depth is not None
            zs.append(self.encode(depth_video(depth)))
        return torch.stack(zs, 1)

    def condition_tensors(self, conditions: list[Conditions]) -> dict[str, torch.Tensor | None]:
        """The reference latents (B, 1, C, h, w), prompt features and object features of a batch."""
        refs = torch.cat([self.encode(image_video(c.reference[None])) for c in conditions])
        objects = None
        if self.config.spec.object_features:
            objects = torch.from_numpy(np.stack([c.object_features for c in conditions]))  # type: ignore[misc]
        return {
            "reference": refs,
            "text": self.encode_prompts([c.prompt for c in conditions]),
            "objects": objects,
        }

    @torch.no_grad()
    def sample_latents(
        self, cond: dict[str, torch.Tensor | None], generator: torch.Generator
    ) -> torch.Tensor:
        """(B, M, F', C, h, w) latents sampled with the folder's scheduler."""
        from diffusers import CogVideoXDPMScheduler

        ref = cond["reference"]
        assert ref is not None and cond["text"] is not None
        b, _, _, h, w = ref.shape
        frames = (self.config.frames - 1) // 4 + 1
        shape = (b, self.model.modalities, frames, self.model.latent_channels, h, w)
        scheduler: Any = self.parts.scheduler()
        scheduler.set_timesteps(self.config.sample_steps, device=self.device)
        x = torch.randn(shape, generator=generator).to(self.device) * scheduler.init_noise_sigma
        dev = {k: None if v is None else v.to(self.device) for k, v in cond.items()}
        old_x0 = None
        timesteps = scheduler.timesteps
        # Stochastic steps (CogVideoX's DPM) draw their noise from the seeded generator too.
        extra = (
            {"generator": generator} if "generator" in inspect.signature(scheduler.step).parameters else {}
        )
        dpm = isinstance(scheduler, CogVideoXDPMScheduler)  # its step also takes the previous x0
        for i, t in enumerate(timesteps):
            inp = scheduler.scale_model_input(x, t)
            with self.precision.autocast():
                pred = self.model(inp, t.expand(b), dev["reference"], dev["text"], dev["objects"])
            flat = pred.float().flatten(1, 2)  # the schedulers step any shape; modalities as frames
            if dpm:
                back = timesteps[i - 1] if i > 0 else None
                step, old_x0 = scheduler.step(
                    flat, old_x0, t, back, x.flatten(1, 2), **extra, return_dict=False
                )
            else:
                step = scheduler.step(flat, t, x.flatten(1, 2), **extra, return_dict=False)[0]
            x = step.view(shape)
        return x.cpu()

    def decode_video(self, latents: torch.Tensor, case: Case) -> Video:
        """One case's latents (M, F', C, h, w) -> its video, frame 0 from the case."""
        cfg = self.config
        rgb01 = self.decode(latents[:1].to(self.device))[0].cpu()  # (3, F, H, W)
        rgb = (rgb01.permute(1, 2, 3, 0).numpy()[: cfg.frames] * 255 + 0.5).astype(np.uint8)
        rgb[0] = case.first_rgb
        depth = None
        if latents.shape[0] > 1:
            rel = self.decode(latents[1:2].to(self.device))[0].mean(0).cpu().numpy()[: cfg.frames]
            depth = (cfg.depth_near_m + rel * (cfg.depth_far_m - cfg.depth_near_m)).astype(np.float32)
            depth[0] = case.first_depth_m
        return Video(rgb=rgb, depth_m=depth)

    def generate(self, case: Case, seed: int = 0) -> Video:
        """One video for ``case``; ``seed`` fixes the sampler's noise."""
        cond = self.condition_tensors([case_conditions(case, self.config, self.objects)])
        latents = self.sample_latents(cond, torch.Generator().manual_seed(seed))
        return self.decode_video(latents[0], case)


def from_checkpoint(
    path: Path, ckpt: dict[str, Any], config: GeneratorConfig, dtype: str = "auto"
) -> CogVideoXDraw2ActPipeline:
    """A paper-config checkpoint (read by ``generator.checkpoint.read_checkpoint``) on top of its
    pretrained folder: the folder it was trained on when it is still there, else
    ``$D2A_COGVIDEOX_WEIGHTS``; the transformer's config must match."""
    recorded = ckpt.get("pretrained", {})
    folder = recorded.get("folder", "")
    if not folder or not Path(folder).is_dir():
        folder = os.environ.get(WEIGHTS_ENV, "") or folder
    assert config.cogvideox is not None
    parts = load_pretrained(folder, dtype=config.cogvideox.dtype)
    trained_on = recorded.get("transformer_config")
    if trained_on is not None and transformer_config(parts.transformer) != trained_on:
        raise GeneratorCheckpointError(
            f"{path} was trained on another transformer than {parts.folder}/transformer (its config differs)"
        )
    model = build_model(config, parts).to(config.cogvideox.dtype)
    load_trained(model, ckpt["model"])
    model.eval()
    return CogVideoXDraw2ActPipeline(config, parts, model, dtype)

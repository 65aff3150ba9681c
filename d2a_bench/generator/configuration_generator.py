"""Typed configurations of the Draw2Act generator (``ours``), its variants and its training."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.policy.configuration_policy import AutoencoderConfig


@dataclass(frozen=True)
class Variant:
    """Which conditions one ablation of the paper's Tables 2-3 gives the denoiser."""

    reference: str
    """Key of ``Case.references``: the image encoded as the reference-frame latent."""
    depth: bool
    """Co-generate the depth video (the "multimodal" rows)."""
    object_features: bool
    """Fuse the object features propagated along the trajectory into every block."""
    coordinates_in_prompt: bool
    """Keep the prompt's pixel coordinates (the first-frame rows see no point information)."""
    label: str


VARIANTS: dict[str, Variant] = {
    "first-frame": Variant("first_frame", False, False, False, "first frame RGB (I2V)"),
    "first-frame-depth": Variant("first_frame", True, False, False, "first frame, RGB + depth"),
    "point": Variant("point_frame", True, False, True, "point image"),
    "trajectory-2d": Variant("trajectory_2d", True, False, True, "2-D trajectory image"),
    "trajectory-3d": Variant("trajectory_3d", True, False, True, "3-D trajectory image"),
    "full": Variant("trajectory_3d", True, True, True, "3-D trajectory + object features (full)"),
}
"""The ablations, weakest conditioning first; ``full`` is Draw2Act."""


def get_variant(name: str) -> Variant:
    if name not in VARIANTS:
        raise InvalidArgumentError(f"unknown generator variant {name!r}; choose one of {', '.join(VARIANTS)}")
    return VARIANTS[name]


BACKBONES = ("unet", "dit")
"""``unet``: the tiny config's video U-Net (``modeling_unet``); ``dit``: the paper config's DiT
(``modeling_generator``)."""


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


@dataclass(frozen=True)
class GeneratorConfig:
    """The denoiser (a video U-Net or a DiT) and what it is conditioned on."""

    variant: str = "full"
    backbone: str = "unet"
    """``unet`` (the ``tiny`` config) or ``dit`` (the ``paper`` config; see :data:`BACKBONES`)."""
    unet: UNetConfig = field(default_factory=UNetConfig)
    autoencoder: AutoencoderConfig = field(
        default_factory=lambda: AutoencoderConfig(latent_channels=4, widths=(32, 64))
    )
    """The generator's autoencoder: the policy's architecture at 4x spatial compression, 4
    channels (32x32x4 latents at 128x128). The policy's own (8x, 8 channels) dissolved the
    5-pixel objects; 8x with 16 channels kept less of them than this after the same training."""
    frames: int = 49
    """Video length; frame 0 is the case's first frame, frames 1 .. frames-1 are generated."""
    temporal_patch: int = 4
    """DiT: frames per token (CogVideoX's VAE compresses time 4x; here the patch embedding does)."""
    patch: int = 8
    """DiT: latent pixels per token side (8 on the 32x32 latent grid: 4x4 tokens per token frame)."""
    dim: int = 192
    """DiT: token width."""
    depth_layers: int = 8
    """DiT: transformer blocks."""
    heads: int = 4
    mlp_ratio: float = 4.0
    text_dim: int = 64
    """Width of the text encoder's token features."""
    text_encoder: str = "offline"
    """``offline`` (the default, no weights) or ``t5`` (local T5 weights, see ``text_encoder``)."""
    object_encoder: str = "patch-projection"
    """``patch-projection`` (offline default) or ``dinov2`` (local weights)."""
    object_dim: int = 64
    """Channels of the object features (``patch-projection`` only; DINOv2 gives 1024)."""
    train_timesteps: int = 1000
    beta_schedule: str = "squaredcos_cap_v2"
    sample_steps: int = 8
    """Sampler steps at inference (DPM-Solver++)."""
    noise_sharing: float = 0.5
    """Fraction of the noise's variance shared by all frames of a video (0: independent frames).
    Measured (``benchmarks/bench_generator_design.py``, equal CPU time): 0.5 lowered the trajectory
    error from 12.0 to 10.2 px at the same joint error."""
    bf16: bool = True
    """Run the denoiser under bfloat16 autocast, in training and sampling (AMX on these CPUs:
    about 2x faster for the U-Net, see ``benchmarks/bench_generator.py``)."""
    depth_near_m: float = 0.85
    depth_far_m: float = 2.0
    """Depth is clipped to [near, far] and scaled to [0, 1] before encoding (as the policy does)."""

    def __post_init__(self) -> None:
        get_variant(self.variant)
        if self.backbone not in BACKBONES:
            raise InvalidArgumentError(
                f"unknown backbone {self.backbone!r}; choose one of {', '.join(BACKBONES)}"
            )
        if self.backbone == "dit":
            if (self.frames - 1) % self.temporal_patch:
                raise InvalidArgumentError("frames - 1 must be a multiple of temporal_patch")
            if self.autoencoder.latent_size % self.patch:
                raise InvalidArgumentError("the latent size must be a multiple of the patch size")
            if self.dim % self.heads:
                raise InvalidArgumentError("dim must be a multiple of heads")
        else:
            levels = len(self.unet.widths)
            if self.autoencoder.latent_size % 2 ** (levels - 1):
                raise InvalidArgumentError(f"the latent size must halve {levels - 1} times for the U-Net")
            if any(not 0 <= lv < levels for lv in (*self.unet.temporal_levels, *self.unet.attention_levels)):
                raise InvalidArgumentError(f"U-Net attention levels must lie in 0 .. {levels - 1}")
            if not 1 <= self.unet.train_window <= self.frames - 1:
                raise InvalidArgumentError(f"the U-Net's train_window must be in 1 .. {self.frames - 1}")
        if self.sample_steps < 1:
            raise InvalidArgumentError("sample_steps must be at least 1")
        if not 0.0 <= self.noise_sharing < 1.0:
            raise InvalidArgumentError("noise_sharing must be in [0, 1)")

    @property
    def spec(self) -> Variant:
        return get_variant(self.variant)

    @property
    def latent_frames(self) -> int:
        """DiT: token frames per generated modality."""
        return (self.frames - 1) // self.temporal_patch

    @property
    def object_frames(self) -> int:
        """Time steps of the object features: one a generated frame (U-Net) or a token frame (DiT)."""
        return self.frames - 1 if self.backbone == "unet" else self.latent_frames

    @property
    def train_window(self) -> int:
        """Generated frames in one training sample: a window (U-Net) or the whole video (DiT)."""
        return self.unet.train_window if self.backbone == "unet" else self.frames - 1

    @property
    def tokens_per_frame(self) -> int:
        return (self.autoencoder.latent_size // self.patch) ** 2

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> GeneratorConfig:
        """From :meth:`to_dict`; checkpoints from before the U-Net (no ``backbone``) hold a DiT."""
        data = {**data, "autoencoder": AutoencoderConfig.from_dict(data["autoencoder"])}
        data.setdefault("backbone", "dit")
        data.setdefault("bf16", False)  # they sampled in float32
        data.setdefault("noise_sharing", 0.0)  # with independent noise a frame
        if "unet" in data:
            data["unet"] = UNetConfig.from_dict(data["unet"])
        return GeneratorConfig(**data)


def preset(name: str, variant: str = "full") -> GeneratorConfig:
    """``tiny`` (a video U-Net that trains on 2 CPU cores) or ``paper`` (the paper's scale).

    ``paper``: 49 frames at 320x320, a 42-layer DiT of width 3072 with 48 heads (CogVideoX-Fun-5B's
    transformer), 2x2 latent patches, T5 text features and DINOv2 object features; for GPUs.
    """
    if name == "tiny":
        return GeneratorConfig(variant=variant)
    if name == "paper":
        return GeneratorConfig(
            variant=variant,
            backbone="dit",
            autoencoder=AutoencoderConfig(image_size=320, latent_channels=16, widths=(64, 128, 256)),
            patch=2,
            dim=3072,
            depth_layers=42,
            heads=48,
            text_dim=4096,
            text_encoder="t5",
            object_encoder="dinov2",
            object_dim=1024,
            sample_steps=50,
        )
    raise InvalidArgumentError(f"unknown generator config {name!r}; choose tiny or paper")


@dataclass(frozen=True)
class GeneratorTrainConfig:
    """How ``train-generator`` trains; recorded in every checkpoint and model card."""

    ae_steps: int = 1200
    ae_batch: int = 16
    ae_lr: float = 1e-3
    object_weight: float = 20.0
    """Extra L1 weight on the manipulated object's pixels: small objects vanish otherwise."""
    steps: int = 12000
    batch: int = 3
    """Videos a step (U-Net: each a window of ``UNetConfig.train_window`` frames)."""
    lr: float = 1e-3
    weight_decay: float = 0.01
    warmup_steps: int = 200
    min_snr_gamma: float = 5.0
    """Min-SNR weighting of the x0 loss (see ``training``)."""
    timestep_bias: float = 1.0
    """Timesteps are drawn with density proportional to ``t ** timestep_bias`` (0: uniform); high
    noise is where a few-step sampler decides the motion, and where x0 prediction is a regression."""
    change_weight: float = 5.0
    """Loss weight where the target latent differs from the first frame's (what moves), else 1."""
    change_threshold: float = 0.1
    """What "differs" means: a normalised latent value more than this away from the first frame's."""
    val_every: int = 500
    checkpoint_every: int = 100
    val_cases: int = 4
    seed: int = 0
    threads: int = 2

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

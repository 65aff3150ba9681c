"""Typed configurations of the policy and its training (the frame autoencoder's is
``d2a_bench.autoencoder.configuration_autoencoder``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from d2a_bench.autoencoder.configuration_autoencoder import AutoencoderConfig
from d2a_bench.checks import check_count
from d2a_bench.errors import InvalidArgumentError

VARIANTS = ("rgbd", "rgb")


@dataclass(frozen=True)
class PolicyConfig:
    """The policy network (see ``modeling_policy``)."""

    variant: str = "rgbd"
    """``rgbd`` (RGB + depth videos) or ``rgb`` (for methods that output no depth)."""
    autoencoder: AutoencoderConfig = field(default_factory=AutoencoderConfig)
    patch: int = 2
    """Patch size on the latent grid."""
    dim: int = 96
    heads: int = 4
    spatial_layers: int = 2
    temporal_layers: int = 2
    cross_layers: int = 1
    max_frames: int = 64
    window: int = 8
    """Frames per window when a whole video is read (``MultimodalPolicy.forward_windows``): the
    training clip length, which ``train-policy`` sets from ``TrainConfig.clip_frames``; 0 reads
    a video in one pass (as every judge before issue 27's windows did)."""
    dropout: float = 0.0
    finetune_encoder: bool = True
    """Train the policy's own copy of the autoencoder's encoder, initialised from it.

    A frozen reconstruction latent keeps too little of the wrist's rotation (a
    few pixels at 128x128): with it, joint 7 regressed towards its mean on
    about one episode in five. The autoencoder itself stays as stage 1 left it.
    """
    wrist_from: str = "fused"
    """Where the policy reads the wrist (joint 7) from: ``fused`` (the decoder of the summed RGB
    and depth tokens, as every other output), ``rgb`` (``rgbd`` only: a head of its own on the RGB
    tokens, before the cross-attention: depth never reaches it; on the 5 held-out cases where the
    RGB-D judge lost the wrist by ~1 rad, with joints 1-6 within 0.02 rad, an RGB-only judge
    trained on the same data read it right, ``docs/design.md``) or ``crop`` (a small CNN on
    a full-resolution ``crop_px`` square of the RGB frame around the hand, whose position a head
    of its own regresses: at the autoencoder's 8x compression the hand is about one latent cell,
    and the wrist's validation error stayed at 0.31-0.36 rad from step 250 to 3000 of training
    on 1500 episodes)."""
    tokens_from: str = "latent"
    """What the patch embedding reads from the policy's encoder (``finetune_encoder`` only):
    ``latent`` (its ``latent_channels`` output, as the autoencoder's bottleneck) or ``features``
    (the ``widths[-1]`` channels before that 1x1 bottleneck, 8x as many numbers at the same
    16x16 grid). A plain per-frame CNN at full resolution read joints 1-6 to ~0.006 rad
    (``docs/design.md``) where the latent-token policy stayed at 0.008-0.020 rad."""
    crop_px: int = 32
    """Side of the hand crop for ``wrist_from="crop"`` [px of the policy's frames]."""
    depth_near_m: float = 0.85
    depth_far_m: float = 2.0
    """Depth is clipped to [near, far] and scaled to [0, 1] before encoding."""

    def __post_init__(self) -> None:
        if self.wrist_from not in ("fused", "rgb", "crop"):
            raise InvalidArgumentError(f"wrist_from is fused, rgb or crop, got {self.wrist_from!r}")
        if self.tokens_from not in ("latent", "features"):
            raise InvalidArgumentError(f"tokens_from is latent or features, got {self.tokens_from!r}")
        if self.tokens_from == "features" and not self.finetune_encoder:
            raise InvalidArgumentError(
                "tokens_from='features' needs the policy's own encoder (finetune_encoder)"
            )
        if self.variant not in VARIANTS:
            raise InvalidArgumentError(
                f"policy variant must be one of {', '.join(VARIANTS)}, got {self.variant!r}"
            )
        if self.autoencoder.latent_size % self.patch:
            raise InvalidArgumentError("the latent size must be a multiple of the patch size")
        if self.window < 0:
            raise InvalidArgumentError(f"window is a frame count (0: one pass), got {self.window}")
        if self.dim % self.heads:
            raise InvalidArgumentError("dim must be a multiple of heads")

    @property
    def uses_depth(self) -> bool:
        return self.variant == "rgbd"

    @property
    def token_channels(self) -> int:
        """Channels of the encoder output the patch embedding reads (see ``tokens_from``)."""
        ae = self.autoencoder
        return ae.widths[-1] if self.tokens_from == "features" else ae.latent_channels

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> PolicyConfig:
        return PolicyConfig(**{**data, "autoencoder": AutoencoderConfig.from_dict(data["autoencoder"])})


@dataclass(frozen=True)
class TrainConfig:
    """How ``train-policy`` trains; recorded in every checkpoint and model card."""

    ae_steps: int = 300
    ae_batch: int = 16
    steps: int = 1500
    batch: int = 8
    clip_frames: int = 8
    """Training clips: this many consecutive frames (inference runs whole episodes)."""
    lr: float = 5e-4
    ae_lr: float = 1e-3
    weight_decay: float = 0.01
    warmup_steps: int = 100
    gripper_weight: float = 0.2
    val_every: int = 250
    checkpoint_every: int = 100
    val_episodes: int = 10
    val_replays: int = 0
    """Also replay this many held-out episodes at each validation (their ground-truth videos ->
    the policy -> the evaluator's replay) and log the success rate: the judge's own ceiling
    during training, its learning curve against CPU time. 0: joint figures only."""
    seed: int = 0
    augment: bool = True
    threads: int = 2

    def __post_init__(self) -> None:
        # A count of 0 or below would train nothing (or only stage 1) and write an untrained checkpoint.
        for name in (
            "ae_steps",
            "ae_batch",
            "steps",
            "batch",
            "clip_frames",
            "val_every",
            "checkpoint_every",
            "threads",
        ):
            check_count(name, getattr(self, name))
        for name in ("warmup_steps", "val_episodes", "val_replays", "seed"):
            check_count(name, getattr(self, name), minimum=0)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

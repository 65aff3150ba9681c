"""The multimodal policy network, as Draw2Act describes it (Sec. III-E).

RGB and depth frames are encoded to latents by the frame autoencoder's encoder
(by default a copy the policy fine-tunes, see ``PolicyConfig.finetune_encoder``),
patch-embedded separately, processed by a spatial then a temporal transformer
per modality, exchanged through a cross-attention block, summed, and decoded
per frame by a ResNet-style head into 7 joint angles and the gripper state.
The ``rgb`` variant drops the depth branch and the cross-attention.

The wrist rotation (joint 7) is not regressed directly: the Panda hand looks
the same turned by 180 degrees, so a single frame shows joint 7 only modulo
pi (a block grasped near +-90 degrees of home is a coin toss, and the L1
optimum between the two answers is wrong for both). The head predicts
(cos 2q7, sin 2q7), which a frame does determine, and :meth:`MultimodalPolicy.joints`
unwraps the angle along the video from its first frame, where the arm is at
home (q7 within +-90 degrees of 0). Between two frames at 8 fps the wrist turns
far less than 90 degrees, so the unwrapping is unique.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from d2a_bench.autoencoder.modeling_autoencoder import FrameAutoencoder
from d2a_bench.policy.configuration_policy import PolicyConfig

OUTPUTS = 9
"""Per frame: joints 1-6 (normalised), cos 2q7, sin 2q7, gripper logit."""
GRIPPER = 8
"""Index of the gripper logit in the output."""


def _layer(cfg: PolicyConfig) -> nn.TransformerEncoderLayer:
    return nn.TransformerEncoderLayer(
        cfg.dim, cfg.heads, 4 * cfg.dim, cfg.dropout, activation="gelu", batch_first=True, norm_first=True
    )


class ModalityEncoder(nn.Module):
    """Latents (B, T, C, h, w) -> tokens (B, T, S, D) after spatial and temporal attention."""

    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        ae = cfg.autoencoder
        self.patch = nn.Conv2d(cfg.token_channels, cfg.dim, cfg.patch, cfg.patch)
        grid = ae.latent_size // cfg.patch
        self.spatial_pos = nn.Parameter(torch.randn(1, grid * grid, cfg.dim) * 0.02)
        self.temporal_pos = nn.Parameter(torch.randn(1, cfg.max_frames, cfg.dim) * 0.02)
        self.spatial = nn.ModuleList(_layer(cfg) for _ in range(cfg.spatial_layers))
        self.temporal = nn.ModuleList(_layer(cfg) for _ in range(cfg.temporal_layers))

    def forward(self, z: torch.Tensor, t0: torch.Tensor) -> torch.Tensor:
        b, t = z.shape[:2]
        x = self.patch(z.flatten(0, 1)).flatten(2).transpose(1, 2)  # (B*T, S, D)
        x = x + self.spatial_pos
        for layer in self.spatial:
            x = layer(x)
        s, d = x.shape[1:]
        # Temporal positions are the frames' indices in the episode, so clips cut
        # from anywhere in training cover every position a full video uses.
        pos = self.temporal_pos[0, t0[:, None] + torch.arange(t)]  # (B, T, D)
        x = x.view(b, t, s, d).transpose(1, 2) + pos[:, None]
        x = x.reshape(b * s, t, d)
        for layer in self.temporal:
            x = layer(x)
        return x.view(b, s, t, d).transpose(1, 2)  # (B, T, S, D)


class CrossAttention(nn.Module):
    """Tokens of one modality attend to the other's tokens of the same frame."""

    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        self.norm_q = nn.LayerNorm(cfg.dim)
        self.norm_kv = nn.LayerNorm(cfg.dim)
        self.attn = nn.MultiheadAttention(cfg.dim, cfg.heads, dropout=cfg.dropout, batch_first=True)
        self.mlp = nn.Sequential(
            nn.LayerNorm(cfg.dim), nn.Linear(cfg.dim, 4 * cfg.dim), nn.GELU(), nn.Linear(4 * cfg.dim, cfg.dim)
        )

    def forward(self, q: torch.Tensor, kv: torch.Tensor) -> torch.Tensor:
        shape = q.shape
        q, kv = q.flatten(0, 1), kv.flatten(0, 1)  # (B*T, S, D)
        kvn = self.norm_kv(kv)
        q = q + self.attn(self.norm_q(q), kvn, kvn, need_weights=False)[0]
        q = q + self.mlp(q)
        return q.view(shape)


class ResidualBlock(nn.Module):
    def __init__(self, channels: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.GroupNorm(8, channels),
            nn.SiLU(),
            nn.Conv2d(channels, channels, 3, 1, 1),
            nn.GroupNorm(8, channels),
            nn.SiLU(),
            nn.Conv2d(channels, channels, 3, 1, 1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class JointDecoder(nn.Module):
    """Per-frame ResNet-style head: a token grid (D, g, g) -> ``outputs`` numbers."""

    def __init__(self, cfg: PolicyConfig, outputs: int = OUTPUTS) -> None:
        super().__init__()
        self.outputs = outputs
        self.grid = cfg.autoencoder.latent_size // cfg.patch
        self.net = nn.Sequential(
            ResidualBlock(cfg.dim),
            nn.Conv2d(cfg.dim, cfg.dim, 3, 2, 1),
            ResidualBlock(cfg.dim),
            nn.AdaptiveAvgPool2d(1),
            nn.Flatten(),
            nn.Linear(cfg.dim, cfg.dim),
            nn.SiLU(),
            nn.Linear(cfg.dim, outputs),
        )

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        b, t, _s, d = tokens.shape
        grid = tokens.reshape(b * t, self.grid, self.grid, d).permute(0, 3, 1, 2)
        return self.net(grid).view(b, t, self.outputs)


HAND = slice(9, 11)
"""Where a ``wrist_from="crop"`` policy's output holds the hand's position (x, y) / frame side."""


def hand_crops(frames: torch.Tensor, centres: torch.Tensor, size: int) -> torch.Tensor:
    """Square crops of ``size`` px around ``centres``, sampled bilinearly (edges repeated).

    Args:
        frames: (N, 3, H, W) in [0, 1], square.
        centres: (N, 2) crop centres (x, y) as fractions of the frame side (docs/design.md's pixel
            convention: 0 the left or top edge, 1 the right or bottom one).
    Returns:
        (N, 3, size, size).
    """
    n, _, h, w = frames.shape
    theta = torch.zeros(n, 2, 3, dtype=frames.dtype, device=frames.device)
    theta[:, 0, 0] = size / w
    theta[:, 1, 1] = size / h
    theta[:, :, 2] = centres * 2 - 1
    grid = F.affine_grid(theta, [n, 3, size, size], align_corners=False)
    return F.grid_sample(frames, grid, mode="bilinear", padding_mode="border", align_corners=False)


class WristFromCrop(nn.Module):
    """(cos 2q7, sin 2q7) of every frame from a full-resolution crop around the hand."""

    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        widths = (32, 64, 96, 96)
        layers: list[nn.Module] = []
        cin = 3
        for k, width in enumerate(widths):
            layers += [nn.Conv2d(cin, width, 3, 1 if k == 0 else 2, 1), nn.GroupNorm(8, width), nn.SiLU()]
            cin = width
        self.net = nn.Sequential(*layers, nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(cin, 2))
        self.size = cfg.crop_px

    def forward(self, rgb: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
        """``rgb`` (B, T, 3, H, W), ``centres`` (B, T, 2) -> (B, T, 2)."""
        b, t = rgb.shape[:2]
        crops = hand_crops(rgb.flatten(0, 1), centres.flatten(0, 1), self.size)
        return self.net(crops * 2 - 1).view(b, t, 2)


class MultimodalPolicy(nn.Module):
    """Videos to per-frame joints.

    Inputs: ``rgb`` (B, T, 3, H, W) in [0, 1]; ``depth`` (B, T, 1, H, W) relative
    depth in [0, 1] (``rgbd`` only). Output: (B, T, ``OUTPUTS``): joints 1-6
    normalised (see ``joint_mean``/``joint_std``), (cos 2q7, sin 2q7) and a
    gripper logit; :meth:`joints` and :meth:`targets` convert to and from radians.
    """

    joint_mean: torch.Tensor
    joint_std: torch.Tensor

    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        self.config = cfg
        self.autoencoder = FrameAutoencoder(cfg.autoencoder)
        self.autoencoder.requires_grad_(False)
        self.encoder = FrameAutoencoder(cfg.autoencoder).encoder if cfg.finetune_encoder else None
        if self.encoder is not None and cfg.tokens_from == "features":  # without the 1x1 bottleneck
            self.encoder = nn.Sequential(*list(self.encoder)[:-1])
        self.rgb = ModalityEncoder(cfg)
        self.depth = ModalityEncoder(cfg) if cfg.uses_depth else None
        self.rgb_from_depth = nn.ModuleList(CrossAttention(cfg) for _ in range(cfg.cross_layers))
        self.depth_from_rgb = nn.ModuleList(CrossAttention(cfg) for _ in range(cfg.cross_layers))
        if not cfg.uses_depth:
            self.rgb_from_depth, self.depth_from_rgb = nn.ModuleList(), nn.ModuleList()
        self.decoder = JointDecoder(cfg)
        # See PolicyConfig.wrist_from: the wrist read from the RGB tokens alone, before any depth,
        # or from a crop around the hand, whose position its own head regresses.
        self.wrist = JointDecoder(cfg, 2) if cfg.uses_depth and cfg.wrist_from == "rgb" else None
        self.hand = JointDecoder(cfg, 2) if cfg.wrist_from == "crop" else None
        self.wrist_crop = WristFromCrop(cfg) if cfg.wrist_from == "crop" else None
        self.register_buffer("joint_mean", torch.zeros(7))
        self.register_buffer("joint_std", torch.ones(7))

    def init_encoder(self) -> None:
        """Starts the policy's own encoder from the (trained) autoencoder's."""
        if self.encoder is not None:
            self.encoder.load_state_dict(self.autoencoder.encoder[: len(self.encoder)].state_dict())

    def _latents(self, frames: torch.Tensor) -> torch.Tensor:
        b, t = frames.shape[:2]
        if self.encoder is not None:
            z = self.encoder(frames.flatten(0, 1) * 2 - 1)  # FrameAutoencoder.encode's scaling
        else:
            with torch.no_grad():
                z = self.autoencoder.encode(frames.flatten(0, 1))
        return z.view(b, t, *z.shape[1:])

    def forward(
        self,
        rgb: torch.Tensor,
        depth: torch.Tensor | None = None,
        t0: torch.Tensor | None = None,
        hand: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """``t0``: (B,) index of each clip's first frame in its episode (0 for whole videos).
        ``hand``: (B, T, 2) where to crop the hand (``wrist_from="crop"``; training passes the true
        position, inference the policy's own estimate, the default)."""
        if t0 is None:
            t0 = torch.zeros(rgb.shape[0], dtype=torch.long)
        return self._read(rgb, *self._encode(rgb, depth), t0, hand)

    def forward_windows(
        self,
        rgb: torch.Tensor,
        depth: torch.Tensor | None = None,
        window: int | None = None,
        stride: int | None = None,
    ) -> torch.Tensor:
        """Whole videos read as the policy was trained to read them: in windows of
        ``config.window`` frames (the training clip length), each at its own temporal positions,
        overlapping by half (the last one ends with the video), their outputs averaged frame by
        frame. The frames are encoded once. Inputs and output as :meth:`forward`'s; ``window``
        (0: one pass) and ``stride`` (default half the window) override the defaults, for
        measuring them (``benchmarks/bench_judge_reading.py``).

        One pass over a whole 48-frame video asks the temporal attention for something it never
        saw in training: on 40 validation episodes the windows cut the error of joints 1-6 by
        1.3-3.5x (docs/judge.md, "Reading in windows")."""
        b, t = rgb.shape[:2]
        w = self.config.window if window is None else window
        if w <= 0 or t <= w:
            return self(rgb, depth)
        hop = max(1, w // 2) if stride is None else stride
        if hop < 1:
            raise ValueError(f"the windows' stride is at least 1 frame, got {hop}")
        latents = self._encode(rgb, depth)
        total: torch.Tensor | None = None
        count = torch.zeros(1, t, 1, device=rgb.device)
        for s in sorted(set(range(0, t - w + 1, hop)) | {t - w}):
            part = slice(s, s + w)
            t0 = torch.full((b,), s, dtype=torch.long, device=rgb.device)
            z_rgb, z_depth = latents[0][:, part], None if latents[1] is None else latents[1][:, part]
            out = self._read(rgb[:, part], z_rgb, z_depth, t0, None)
            if total is None:
                total = torch.zeros(b, t, out.shape[-1], dtype=out.dtype, device=out.device)
            total[:, part] += out
            count[:, part] += 1
        assert total is not None
        return total / count

    def _encode(
        self, rgb: torch.Tensor, depth: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The frames' latents (or encoder features): RGB, and depth for ``rgbd``."""
        if self.depth is None:
            return self._latents(rgb), None
        if depth is None:
            raise ValueError("the rgbd policy needs a depth video")
        return self._latents(rgb), self._latents(depth.expand(-1, -1, 3, -1, -1))

    def _read(
        self,
        rgb: torch.Tensor,
        z_rgb: torch.Tensor,
        z_depth: torch.Tensor | None,
        t0: torch.Tensor,
        hand: torch.Tensor | None,
    ) -> torch.Tensor:
        """Everything after the encoder, on one clip: tokens, attention, the heads."""
        if int(t0.max()) + rgb.shape[1] > self.config.max_frames:
            raise ValueError(f"the policy handles at most {self.config.max_frames} frames")
        a = self.rgb(z_rgb, t0)
        rgb_tokens = a
        if self.depth is not None and z_depth is not None:
            b = self.depth(z_depth, t0)
            for to_a, to_b in zip(self.rgb_from_depth, self.depth_from_rgb, strict=True):
                a, b = to_a(a, b), to_b(b, a)
            a = a + b
        out = self.decoder(a)
        if self.wrist is not None:
            out = torch.cat([out[..., :6], self.wrist(rgb_tokens), out[..., 8:]], -1)
        if self.hand is not None and self.wrist_crop is not None:
            where = self.hand(a)
            centres = where.detach() if hand is None else hand
            wrist = self.wrist_crop(rgb, centres.clamp(0, 1))
            out = torch.cat([out[..., :6], wrist, out[..., 8:], where], -1)
        return out

    def targets(self, joints: torch.Tensor) -> torch.Tensor:
        """Joint angles [rad] (..., 7) -> the regression targets (..., 8) the head predicts."""
        q7 = joints[..., 6]
        normalised = (joints[..., :6] - self.joint_mean[:6]) / self.joint_std[:6]
        return torch.cat([normalised, torch.cos(2 * q7)[..., None], torch.sin(2 * q7)[..., None]], -1)

    def joints(self, out: torch.Tensor) -> torch.Tensor:
        """Joint angles [rad] (B, T, 7) from the network output of whole videos (see the module doc)."""
        arm = out[..., :6] * self.joint_std[:6] + self.joint_mean[:6]
        wrapped = 0.5 * torch.atan2(out[..., 7], out[..., 6])  # q7 modulo pi, in (-pi/2, pi/2]
        step = torch.diff(wrapped, dim=-1)
        step = step - math.pi * torch.round(step / math.pi)
        q7 = torch.cat([wrapped[..., :1], wrapped[..., :1] + torch.cumsum(step, -1)], -1)
        return torch.cat([arm, q7[..., None]], -1)

    @staticmethod
    def gripper_logit(out: torch.Tensor) -> torch.Tensor:
        """The gripper-closed logit (B, T) from the network output."""
        return out[..., GRIPPER]

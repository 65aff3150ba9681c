"""The ``tiny`` config's Draw2Act denoiser: a latent video U-Net.

One sample is a sequence of frames on the autoencoder's 32x32 latent grid: the
reference frame first (the paper's reference latent, entering along time),
then the generated frames (their indices in 1 .. N-1: a window of consecutive
frames in training, the whole video when sampling). The reference frame holds
the reference latent and the first frame's latents; a generated frame holds
its noisy latents and the first frame's. Each kind has its own input
convolution; every later layer is shared by all frames.

Per level (32x32, 16x16, 8x8 by default): residual blocks FiLM-modulated by the
diffusion time and the frame's index; the paper's fusion block
``h' = h + LayerNorm(y * G) * (y * G)`` adding the object features, pooled to
the level's resolution, at the start of every level on the way down and up
(zero on the reference frame and away from the object, where it changes
nothing); spatial self-attention and cross-attention to the prompt's tokens
at the coarse levels; temporal attention across frames at the lower levels.
Temporal attention is local (a frame sees the frames at most
``temporal_reach`` away, and the reference frame, which sees only itself), so
a training window and a whole video give every frame the same neighbourhood.

The prediction is the clean latents x0 as the first frame's latents plus a
learned change (the last convolution starts at zero: the untrained network
copies the first frame), so the capacity goes to what moves.

Departures from the paper for two CPU cores, each measured (README, "The shipped
model"): RGB and depth latents are stacked as channels of one frame rather than
concatenated along time (one pass over the frames instead of two), and time is
modelled by per-frame 2-D convolutions with temporal attention at the lower
resolutions rather than by full 3-D attention.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.generator.layers import Attention, FusionBlock, timestep_features
from d2a_bench.generator.variants.base import CONTROLS


class ResBlock(nn.Module):
    """GroupNorm-SiLU-conv twice, FiLM of the embedding in between, and a skip connection."""

    def __init__(self, cin: int, cout: int, emb_dim: int, groups: int) -> None:
        super().__init__()
        self.norm1 = nn.GroupNorm(groups, cin)
        self.conv1 = nn.Conv2d(cin, cout, 3, padding=1)
        self.film = nn.Linear(emb_dim, 2 * cout)
        self.norm2 = nn.GroupNorm(groups, cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1)
        nn.init.zeros_(self.conv2.weight)
        nn.init.zeros_(self.conv2.bias)  # type: ignore[arg-type]
        self.skip: nn.Module = nn.Conv2d(cin, cout, 1) if cin != cout else nn.Identity()

    def forward(self, x: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        """x (BF, cin, H, W), emb (BF, emb_dim) -> (BF, cout, H, W)."""
        h = self.conv1(F.silu(self.norm1(x)))
        scale, shift = self.film(emb)[:, :, None, None].chunk(2, 1)
        h = self.conv2(F.silu(self.norm2(h) * (1 + scale) + shift))
        return self.skip(x) + h


class ObjectFusion(nn.Module):
    """The fusion block on feature maps: object features projected (no bias) to the level's width.

    Computed only at the positions whose object features are not all zero: elsewhere (the
    reference frame, everywhere away from the object: all but about 0.4 % of a frame's cells)
    the block changes nothing, exactly, so the dense computation was 15 % of a sampling pass
    spent on adding zeros (issue 28)."""

    def __init__(self, object_dim: int, width: int) -> None:
        super().__init__()
        self.proj = nn.Conv2d(object_dim, width, 1, bias=False)  # zero features stay zero
        self.fusion = FusionBlock(width)

    def forward(self, h: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """h (BF, C, H, W), y (BF, object_dim, H, W) -> (BF, C, H, W)."""
        bf, c, hh, ww = h.shape
        frame, position = (y.abs().amax(1).flatten(1) > 0).nonzero(as_tuple=True)
        if frame.numel() == 0:
            return h
        ys = y.flatten(2)[frame, :, position]  # (K, object_dim): the active positions only
        rows = h.permute(0, 2, 3, 1).reshape(bf * hh * ww, c)  # a view when h is channels_last
        flat = frame * (hh * ww) + position
        fused = self.fusion(rows[flat], F.linear(ys, self.proj.weight[:, :, 0, 0]))
        # The dense sum's dtype (under bfloat16 autocast the LayerNorm's float32 promotes h).
        rows = rows.to(torch.promote_types(rows.dtype, fused.dtype))
        return rows.index_copy(0, flat, fused.to(rows.dtype)).reshape(bf, hh, ww, c).permute(0, 3, 1, 2)


class SpatialAttention(nn.Module):
    """Self-attention over a frame's positions, then cross-attention to the prompt's tokens."""

    def __init__(self, width: int, heads: int, text_dim: int | None) -> None:
        """``text_dim`` None: self-attention only (a variant without a prompt)."""
        super().__init__()
        self.norm = nn.LayerNorm(width)
        self.attn = Attention(width, heads, zero_out=True, short=True)
        self.norm_cross = nn.LayerNorm(width) if text_dim else None
        self.cross = Attention(width, heads, kv_dim=text_dim, zero_out=True, short=True) if text_dim else None

    def forward(
        self, h: torch.Tensor, text: torch.Tensor | None, text_valid: torch.Tensor | None
    ) -> torch.Tensor:
        """h (BF, C, H, W); text (BF, L, text_dim), text_valid (BF, L)."""
        x = h.flatten(2).transpose(1, 2)
        y = self.norm(x)
        x = x + self.attn(y, y)
        if self.cross is not None and self.norm_cross is not None:
            x = x + self.cross(self.norm_cross(x), text, text_valid)
        return x.transpose(1, 2).reshape(h.shape)


class TemporalAttention(nn.Module):
    """Attention along time at every position, within the frames a mask allows."""

    def __init__(self, width: int, heads: int, emb_dim: int) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(width)
        self.position = nn.Linear(emb_dim, width)
        self.attn = Attention(width, heads, zero_out=True, short=True)

    def forward(self, h: torch.Tensor, frame_emb: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """h (B*F, C, H, W); frame_emb (B*F, emb_dim); mask (B, F, F), True where frame i sees j."""
        b, f = mask.shape[:2]
        _, c, hh, ww = h.shape
        x = h.reshape(b, f, c, hh * ww).permute(0, 3, 1, 2).reshape(b * hh * ww, f, c)
        pos = self.position(frame_emb).reshape(b, 1, f, c).expand(-1, hh * ww, -1, -1).reshape(-1, f, c)
        y = self.norm(x) + pos
        m = mask[:, None].expand(-1, hh * ww, -1, -1).reshape(b * hh * ww, 1, f, f)
        x = x + self.attn(y, y, mask=m)
        return x.reshape(b, hh * ww, f, c).permute(0, 2, 3, 1).reshape(h.shape)


class ControlEncoder(nn.Module):
    """The seed baselines' control network on the tiny U-Net: per-frame control maps (on the latent
    grid) through a small convolutional encoder, one feature map a U-Net level (widths as the
    U-Net's; each level halves the resolution). How they enter is each level's business
    (:class:`Level`, ``Variant.injection``)."""

    def __init__(self, channels: int, widths: tuple[int, ...]) -> None:
        super().__init__()
        w0 = widths[0]
        self.stem = nn.Sequential(
            nn.Conv2d(channels, w0, 3, padding=1), nn.SiLU(), nn.Conv2d(w0, w0, 3, padding=1)
        )
        self.down = nn.ModuleList(
            nn.Sequential(nn.SiLU(), nn.Conv2d(widths[k - 1], widths[k], 3, stride=2, padding=1))
            for k in range(1, len(widths))
        )

    def forward(self, maps: torch.Tensor) -> dict[str, torch.Tensor]:
        """maps (BF, channels, h, w) -> {"control{size}": (BF, width, size, size)} a level."""
        f = self.stem(maps)
        out = {f"control{f.shape[-1]}": f}
        for down in self.down:
            f = down(f)
            out[f"control{f.shape[-1]}"] = f
        return out


def _zero_conv(cin: int, cout: int) -> nn.Conv2d:
    conv = nn.Conv2d(cin, cout, 1)
    nn.init.zeros_(conv.weight)
    nn.init.zeros_(conv.bias)  # type: ignore[arg-type]
    return conv


class Level(nn.Module):
    """One resolution of the U-Net's down or up path: fusion, residual blocks, attention."""

    def __init__(
        self,
        cins: list[int],
        cout: int,
        cfg: GeneratorConfig,
        level: int,
        emb_dim: int,
        text_dim: int,
        fuse_width: int | None,
        role: str = "down",
    ) -> None:
        """``cins``: each block's input channels (skips included); ``fuse_width``: the incoming
        channels, where the object features are fused (None: no fusion here); ``role``: down,
        mid or up (where a control network's features enter, ``Variant.injection``)."""
        super().__init__()
        u = cfg.unet
        fuse = cfg.spec.object_features and fuse_width is not None
        self.fusion = ObjectFusion(cfg.object_dim, fuse_width) if fuse and fuse_width else None
        self.blocks = nn.ModuleList(ResBlock(cin, cout, emb_dim, u.groups) for cin in cins)
        # Attention once a level, after its last block: most of the cost is in the convolutions.
        text = text_dim if cfg.spec.text else None
        self.spatial = SpatialAttention(cout, u.heads, text) if level in u.attention_levels else None
        self.temporal = TemporalAttention(cout, u.heads, emb_dim) if level in u.temporal_levels else None
        # The control network's features at this level (u.widths[level] channels), as the variant
        # injects them:
        injection, width = cfg.spec.injection, u.widths[level]
        # adapter (MotionCtrl): added to the encoder's features as a down level starts, plainly initialised;
        self.adapter = nn.Conv2d(width, cins[0], 1) if injection == "adapter" and role == "down" else None
        # adaptive-norm (Tora): a scale and shift before every block of every level, starting at none;
        norm = injection == "adaptive-norm"
        self.modulation = nn.ModuleList(_zero_conv(width, 2 * cin) for cin in cins) if norm else None
        # controlnet (DragAnything, LeviTor): zero-initialised residuals on each skip and the middle.
        self.residuals = (
            nn.ModuleList(_zero_conv(width, cout) for _ in cins)
            if injection == "controlnet" and role in ("down", "mid")
            else None
        )
        self.role = role

    def forward(
        self, h: torch.Tensor, ctx: dict[str, torch.Tensor], skips: list[torch.Tensor] | None
    ) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """Runs the level; on the way up ``skips`` are popped and concatenated before each block."""
        if self.fusion is not None:
            h = self.fusion(h, ctx[f"objects{h.shape[-1]}"])
        control = ctx.get(f"control{h.shape[-1]}")
        if self.adapter is not None:
            h = h + self.adapter(control)
        outs = []
        for k, block in enumerate(self.blocks):
            if skips is not None:
                h = torch.cat([h, skips.pop()], 1)
            if self.modulation is not None:
                scale, shift = self.modulation[k](control).chunk(2, 1)
                h = h * (1 + scale) + shift
            h = block(h, ctx["emb"])
            if k == len(self.blocks) - 1:
                if self.spatial is not None:
                    h = self.spatial(h, ctx.get("text"), ctx.get("text_valid"))
                if self.temporal is not None:
                    h = self.temporal(h, ctx["frame_emb"], ctx["mask"])
            if self.residuals is None:
                outs.append(h)
            elif self.role == "mid":
                h = h + self.residuals[k](control)
            else:  # the skip carries the residual, the path down does not (as in ControlNet)
                outs.append(h + self.residuals[k](control))
        return h, outs


class Draw2ActUNet(nn.Module):
    """x0 prediction for a window of RGB (and depth) latent frames; see the module docstring."""

    latent_mean: torch.Tensor
    latent_std: torch.Tensor

    def __init__(self, cfg: GeneratorConfig, text_dim: int) -> None:
        super().__init__()
        self.config = cfg
        u = cfg.unet
        c = cfg.autoencoder.latent_channels
        m = 2 if cfg.spec.depth else 1
        w = list(u.widths)
        emb_dim = 4 * w[0]
        self.emb_dim = emb_dim
        self.time = nn.Sequential(nn.Linear(w[0], emb_dim), nn.SiLU(), nn.Linear(emb_dim, emb_dim))
        self.frame = nn.Sequential(nn.Linear(w[0], emb_dim), nn.SiLU(), nn.Linear(emb_dim, emb_dim))
        self.reference_frame = nn.Parameter(torch.zeros(emb_dim))
        text_width = w[-1]
        self.text_proj = (
            nn.Sequential(
                nn.Linear(text_dim, text_width),
                nn.GELU(approximate="tanh"),
                nn.Linear(text_width, text_width),
            )
            if cfg.spec.text
            else None  # no prompt: no prompt attention either
        )
        kind = cfg.spec.control
        self.control = (
            ControlEncoder(CONTROLS[kind] + (c if kind == "entity" else 0), tuple(w)) if kind else None
        )
        # A generated frame holds every modality as channels, or (modalities along time, the paper's
        # layout) one modality: then the sequence has M frames a time step, told apart by an embedding.
        self.along_time = u.modalities_along_time and m > 1
        per_frame = c if self.along_time else m * c
        self.modality = nn.Parameter(torch.zeros(m, emb_dim)) if self.along_time else None
        self.in_frame = nn.Conv2d(2 * per_frame, w[0], 3, padding=1)
        self.in_reference = nn.Conv2d(c + m * c, w[0], 3, padding=1)

        # Down: `blocks` residual blocks a level, each output kept as a skip; up: as many blocks,
        # each taking one skip (concatenated); a single block with attention in the middle.
        self.down = nn.ModuleList()
        self.downsample = nn.ModuleList()
        skip_widths: list[int] = []
        cin = w[0]
        for level, width in enumerate(w):
            cins = [cin] + [width] * (u.blocks - 1)
            self.down.append(Level(cins, width, cfg, level, emb_dim, text_width, fuse_width=cin))
            skip_widths += [width] * u.blocks
            cin = width
            if level < len(w) - 1:
                self.downsample.append(nn.Conv2d(width, w[level + 1], 3, stride=2, padding=1))
                cin = w[level + 1]
        last = len(w) - 1
        # The last down level fused the objects at this resolution already.
        self.mid = Level([w[-1]], w[-1], cfg, last, emb_dim, text_width, fuse_width=None, role="mid")
        self.up = nn.ModuleList()
        self.upsample = nn.ModuleList()
        for level in reversed(range(len(w))):
            width = w[level]
            incoming, cins = cin, []
            for _ in range(u.blocks):
                cins.append(cin + skip_widths.pop())
                cin = width
            up = Level(cins, width, cfg, level, emb_dim, text_width, fuse_width=incoming, role="up")
            self.up.append(up)
            if level > 0:
                self.upsample.append(nn.Conv2d(width, w[level - 1], 3, padding=1))
                cin = w[level - 1]
        self.norm_out = nn.GroupNorm(u.groups, w[0])
        self.out = nn.Conv2d(w[0], per_frame, 3, padding=1)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)  # type: ignore[arg-type]
        # Per-modality latent statistics (RGB, depth), set from the training data.
        self.register_buffer("latent_mean", torch.zeros(2, c))
        self.register_buffer("latent_std", torch.ones(2, c))

    @property
    def modalities(self) -> int:
        return 2 if self.config.spec.depth else 1

    def temporal_mask(self, frames: torch.Tensor) -> torch.Tensor:
        """(B, 1 + T, 1 + T) who sees whom: the reference frame (first) only itself; a generated
        frame the reference and the frames at most ``temporal_reach`` away."""
        b = frames.shape[0]
        idx = torch.cat([torch.zeros(b, 1, dtype=frames.dtype, device=frames.device), frames], 1)
        near = (idx[:, :, None] - idx[:, None, :]).abs() <= self.config.unet.temporal_reach
        is_ref = torch.zeros_like(near)
        is_ref[:, :, 0] = True
        mask = near | is_ref
        mask[:, 0, 1:] = False
        return mask

    def _per_frame(self, maps: torch.Tensor, modalities: int) -> torch.Tensor:
        """(B, C, T, h, w) maps of the generated frames -> (B * F, C, h, w) in the sequence's
        frame order: zero on the reference frame, repeated for each modality's frame."""
        if self.along_time:
            maps = maps.repeat(1, 1, modalities, 1, 1)
        y = torch.cat([torch.zeros_like(maps[:, :, :1]), maps], 2)
        return y.permute(0, 2, 1, 3, 4).flatten(0, 1)

    def forward(
        self,
        noisy: torch.Tensor,
        t: torch.Tensor,
        reference: torch.Tensor,
        text: torch.Tensor,
        text_valid: torch.Tensor,
        objects: torch.Tensor | None = None,
        base: torch.Tensor | None = None,
        frames: torch.Tensor | None = None,
        control: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Predicts the clean latents of the given frames.

        Args:
            noisy: (B, M, C, T, h, w) normalised noisy latents of M modalities (RGB[, depth]).
            t: (B,) diffusion timesteps.
            reference: (B, C, h, w) normalised reference-frame latent.
            text: (B, L, text_dim) prompt token features; ``text_valid`` (B, L) marks real tokens.
            objects: (B, object_dim, T, h, w) object features at these frames (full variant).
            base: (B, M, C, h, w) normalised latents of the first frame (required).
            frames: (B, T) the frames' indices in 1 .. N-1 (default: 1 .. T).
            control: (B, channels, T, h, w) control maps at these frames (the seed baselines'
                variants, ``Variant.control``).

        Returns:
            (B, M, C, T, h, w) predicted clean latents: ``base`` plus the network's change.
        """
        cfg = self.config
        b, m, c, n, hh, ww = noisy.shape
        if base is None:
            raise ValueError("the U-Net predicts a change to the first frame: pass its latents as base")
        if frames is None:
            frames = torch.arange(1, n + 1, device=noisy.device).expand(b, -1)
        flat_base = base.reshape(b, m * c, hh, ww)
        if self.along_time:  # frames ordered modality by modality: (B, M * T, C, h, w)
            per_frame = noisy.transpose(2, 3).reshape(b, m * n, c, hh, ww)
            frame_base = base[:, :, None].expand(-1, -1, n, -1, -1, -1).reshape(b, m * n, c, hh, ww)
            frames = frames.repeat(1, m)
        else:
            per_frame = noisy.permute(0, 3, 1, 2, 4, 5).reshape(b, n, m * c, hh, ww)
            frame_base = flat_base[:, None].expand(-1, n, -1, -1, -1)
        seq = per_frame.shape[1]  # generated frames in the sequence
        f = seq + 1
        x_frames = torch.cat([per_frame, frame_base], 2).flatten(0, 1)
        x_ref = torch.cat([reference, flat_base], 1)
        h = torch.cat(
            [self.in_reference(x_ref)[:, None], self.in_frame(x_frames).reshape(b, seq, -1, hh, ww)], 1
        ).reshape(b * f, -1, hh, ww)
        h = h.contiguous(memory_format=torch.channels_last)

        w0 = cfg.unet.widths[0]
        t_emb = self.time(timestep_features(t, w0))  # (B, E)
        f_emb = self.frame(timestep_features(frames.reshape(-1), w0)).reshape(b, seq, -1)
        if self.modality is not None:
            f_emb = f_emb + self.modality.repeat_interleave(n, 0)[None]
        frame_emb = torch.cat([self.reference_frame.expand(b, 1, -1), f_emb], 1)  # (B, F, E)
        ctx: dict[str, torch.Tensor] = {
            "emb": (frame_emb + t_emb[:, None]).reshape(b * f, -1),
            "frame_emb": frame_emb.reshape(b * f, -1),
            "mask": self.temporal_mask(frames),
        }
        if self.text_proj is not None:
            ctx["text"] = self.text_proj(text).repeat_interleave(f, 0)
            ctx["text_valid"] = text_valid.repeat_interleave(f, 0)
        if cfg.spec.object_features:
            if objects is None:
                raise ValueError("the full variant needs object features")
            y = self._per_frame(objects, m)
            for level in range(len(cfg.unet.widths)):
                size = hh // 2**level
                ctx[f"objects{size}"] = y if level == 0 else F.adaptive_avg_pool2d(y, size)
        if self.control is not None:
            if control is None:
                raise ValueError(f"the {cfg.variant} variant needs its control maps")
            ctx.update(self.control(self._per_frame(control, m).to(h.dtype)))

        skips: list[torch.Tensor] = []
        for level, down in enumerate(self.down):
            h, outs = down(h, ctx, None)
            skips += outs
            if level < len(self.downsample):
                h = self.downsample[level](h)
        h, _ = self.mid(h, ctx, None)
        for k, up in enumerate(self.up):
            h, _ = up(h, ctx, skips)
            if k < len(self.upsample):
                h = self.upsample[k](F.interpolate(h, scale_factor=2.0, mode="nearest"))
        out = self.out(F.silu(self.norm_out(h))).reshape(b, f, -1, hh, ww)[:, 1:]
        if self.along_time:
            change = out.reshape(b, m, n, c, hh, ww).transpose(2, 3)
        else:
            change = out.reshape(b, n, m, c, hh, ww).permute(0, 2, 3, 1, 4, 5)
        return change.float() + base[:, :, :, None]

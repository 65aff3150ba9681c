"""The paper config's Draw2Act denoiser (paper Sec. III): a DiT over reference, RGB and depth latents.

Input sequence, concatenated along time and embedded by ONE shared patch
embedding (a Conv3d over ``temporal_patch`` x ``patch`` x ``patch`` latent
cells): the reference-frame latent (repeated over one temporal patch), the
noisy RGB latents of frames 1 .. N-1 and, for the multimodal variants, the
noisy depth latents of the same frames. Learned spatial, temporal and
modality embeddings tell the tokens apart. Every block is
adaLN-Zero-modulated by the diffusion time (as DiT / CogVideoX), and does, in
order: the paper's fusion of the object features into the video tokens,
``h' = h + LayerNorm(y * G) * (y * G)`` with ``G = sigmoid(W_g y + b_g)``;
full self-attention over all tokens (both modalities and the reference);
cross-attention to the prompt's token features; an MLP. The object features
enter after their own patch embedding, a spatial downsampling to the token
grid (time is already at the token rate, see ``conditioning``).

The network predicts the clean latents x0 (diffusers' ``prediction_type="sample"``)
as the first frame's latents held over time plus a learned change: most of a
robot video is the static scene, and with the head zero-initialised the
untrained model starts as "copy the first frame", so the capacity of the
narrow per-token head goes to what moves. ``training`` explains the choice of
x0 and how its loss relates to the paper's epsilon objective.
"""

from __future__ import annotations

import torch
from torch import nn

from d2a_bench.generator.configuration_generator import GeneratorConfig
from d2a_bench.generator.layers import Attention, FusionBlock, timestep_features


class DiTBlock(nn.Module):
    def __init__(self, cfg: GeneratorConfig) -> None:
        super().__init__()
        d = cfg.dim
        self.fusion = FusionBlock(d) if cfg.spec.object_features else None
        self.norm1 = nn.LayerNorm(d, elementwise_affine=False)
        self.attn = Attention(d, cfg.heads)
        self.norm_cross = nn.LayerNorm(d)
        self.cross = Attention(d, cfg.heads, kv_dim=d)
        self.norm2 = nn.LayerNorm(d, elementwise_affine=False)
        hidden = int(d * cfg.mlp_ratio)
        self.mlp = nn.Sequential(nn.Linear(d, hidden), nn.GELU(approximate="tanh"), nn.Linear(hidden, d))
        modulation = nn.Linear(d, 6 * d)
        nn.init.zeros_(modulation.weight)
        nn.init.zeros_(modulation.bias)
        self.ada = nn.Sequential(nn.SiLU(), modulation)

    def forward(
        self,
        h: torch.Tensor,
        c: torch.Tensor,
        text: torch.Tensor,
        text_valid: torch.Tensor,
        objects: torch.Tensor | None,
        video: slice,
    ) -> torch.Tensor:
        if self.fusion is not None and objects is not None:
            fused = self.fusion(h[:, video], objects)
            h = torch.cat([h[:, : video.start], fused, h[:, video.stop :]], 1)
        s1, b1, g1, s2, b2, g2 = self.ada(c)[:, None].chunk(6, -1)
        x = self.norm1(h) * (1 + s1) + b1
        h = h + g1 * self.attn(x, x)
        h = h + self.cross(self.norm_cross(h), text, text_valid)
        x = self.norm2(h) * (1 + s2) + b2
        return h + g2 * self.mlp(x)


class Draw2ActDiT(nn.Module):
    """x0 prediction for RGB (and depth) latents given the reference latent, prompt and object features."""

    latent_mean: torch.Tensor
    latent_std: torch.Tensor

    def __init__(self, cfg: GeneratorConfig, text_dim: int) -> None:
        super().__init__()
        self.config = cfg
        c, d, p, tp = cfg.autoencoder.latent_channels, cfg.dim, cfg.patch, cfg.temporal_patch
        self.patch_embed = nn.Conv3d(c, d, kernel_size=(tp, p, p), stride=(tp, p, p))
        self.object_embed = (
            nn.Conv3d(cfg.object_dim, d, kernel_size=(1, p, p), stride=(1, p, p))
            if cfg.spec.object_features
            else None
        )
        self.spatial = nn.Parameter(torch.zeros(1, 1, cfg.tokens_per_frame, d))
        self.temporal = nn.Parameter(torch.zeros(1, cfg.latent_frames + 1, 1, d))
        self.modality = nn.Parameter(torch.zeros(3, d))
        for param in (self.spatial, self.temporal, self.modality):
            nn.init.normal_(param, std=0.02)
        self.text_proj = nn.Sequential(nn.Linear(text_dim, d), nn.GELU(approximate="tanh"), nn.Linear(d, d))
        self.time = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
        self.blocks = nn.ModuleList(DiTBlock(cfg) for _ in range(cfg.depth_layers))
        self.norm_out = nn.LayerNorm(d, elementwise_affine=False)
        modulation = nn.Linear(d, 2 * d)
        self.ada_out = nn.Sequential(nn.SiLU(), modulation)
        self.out = nn.Linear(d, tp * p * p * c)
        for layer in (modulation, self.out):
            nn.init.zeros_(layer.weight)
            nn.init.zeros_(layer.bias)
        # Per-modality latent statistics (RGB, depth), set from the training data.
        self.register_buffer("latent_mean", torch.zeros(2, c))
        self.register_buffer("latent_std", torch.ones(2, c))

    @property
    def modalities(self) -> int:
        return 2 if self.config.spec.depth else 1

    def _embed(self, z: torch.Tensor) -> torch.Tensor:
        """(B, C, T, h, w) latents -> (B, T / tp, tokens_per_frame, dim)."""
        return self.patch_embed(z).flatten(3).permute(0, 2, 3, 1)

    def _unembed(self, tokens: torch.Tensor) -> torch.Tensor:
        """(B, T / tp * tokens_per_frame, dim) -> (B, C, T, h, w)."""
        cfg = self.config
        c, p, tp = cfg.autoencoder.latent_channels, cfg.patch, cfg.temporal_patch
        g = cfg.autoencoder.latent_size // p
        b = tokens.shape[0]
        x = self.out(tokens).view(b, -1, g, g, tp, p, p, c)  # (B, n, gy, gx, tp, py, px, C)
        return x.permute(0, 7, 1, 4, 2, 5, 3, 6).reshape(b, c, -1, g * p, g * p)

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
    ) -> torch.Tensor:
        """Predicts the clean latents (of the whole video: ``frames`` must be None or all of them).

        Args:
            noisy: (B, M, C, T, h, w) normalised noisy latents of the M modalities (RGB[, depth]),
                T = frames - 1.
            t: (B,) diffusion timesteps.
            reference: (B, C, h, w) normalised reference-frame latent.
            text: (B, L, text_dim) prompt token features; ``text_valid`` (B, L) marks real tokens.
            objects: (B, object_dim, T / temporal_patch, h, w) object features (full variant).
            base: (B, M, C, h, w) normalised latents of the first frame (RGB[, depth]); the
                prediction is ``base`` (held over time) plus the network's output.

        Returns:
            (B, M, C, T, h, w) predicted clean latents.
        """
        cfg = self.config
        m = noisy.shape[1]
        ref = reference[:, :, None].expand(-1, -1, cfg.temporal_patch, -1, -1)
        parts = [self._embed(ref) + self.temporal[:, :1] + self.modality[0]]
        for k in range(m):
            parts.append(self._embed(noisy[:, k]) + self.temporal[:, 1:] + self.modality[1 + k])
        h = torch.cat(parts, 1) + self.spatial
        h = h.flatten(1, 2)
        n_ref, n_mod = cfg.tokens_per_frame, cfg.latent_frames * cfg.tokens_per_frame
        video = slice(n_ref, n_ref + m * n_mod)
        y = None
        if self.object_embed is not None:
            if objects is None:
                raise ValueError("the full variant needs object features")
            y = self.object_embed(objects).flatten(3).permute(0, 2, 3, 1).flatten(1, 2)
            y = y.repeat(1, m, 1)  # the same object features for the RGB and the depth tokens
        c = self.time(timestep_features(t, cfg.dim))
        ctx = self.text_proj(text)
        for block in self.blocks:
            h = block(h, c, ctx, text_valid, y, video)
        s, sh = self.ada_out(c)[:, None].chunk(2, -1)
        h = self.norm_out(h) * (1 + s) + sh
        outs = [self._unembed(h[:, n_ref + k * n_mod : n_ref + (k + 1) * n_mod]) for k in range(m)]
        pred = torch.stack(outs, 1)
        if base is not None:
            pred = pred + base[:, :, :, None]
        return pred

"""Layers both denoisers share: diffusion-time features, attention, and the paper's fusion block."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def timestep_features(t: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal features (B, dim) of diffusion timesteps (or any positions) (B,)."""
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32, device=t.device) / half)
    args = t.float()[:, None] * freqs[None]
    return torch.cat([torch.cos(args), torch.sin(args)], -1)


class FusionBlock(nn.Module):
    """The paper's gated fusion of object features ``y`` into hidden states ``h`` (same shape, channels last).

    ``h' = h + LayerNorm(y * G) * (y * G)`` with ``G = sigmoid(W_g y + b_g)``: where ``y`` is zero
    (away from the object) ``h`` passes unchanged.
    """

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.gate = nn.Linear(dim, dim)
        self.norm = nn.LayerNorm(dim)

    def forward(self, h: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        m = y * torch.sigmoid(self.gate(y))
        return h + self.norm(m) * m


class Attention(nn.Module):
    """Multi-head attention of ``x`` (B, n, dim) over ``context`` (B, m, kv_dim).

    ``valid`` (B, m) marks the context rows to attend to; ``mask`` (broadcastable to
    (B, heads, n, m), True = attend) restricts it further.
    """

    def __init__(
        self, dim: int, heads: int, kv_dim: int | None = None, zero_out: bool = False, short: bool = False
    ) -> None:
        """``short``: plain batched matmuls instead of the fused kernel, several times faster
        (backward included) for the many short sequences of temporal and 8x8 attention on CPU."""
        super().__init__()
        self.heads = heads
        self.short = short
        self.q = nn.Linear(dim, dim)
        self.kv = nn.Linear(kv_dim or dim, 2 * dim)
        self.out = nn.Linear(dim, dim)
        if zero_out:  # a residual branch that starts as the identity
            nn.init.zeros_(self.out.weight)
            nn.init.zeros_(self.out.bias)

    def forward(
        self,
        x: torch.Tensor,
        context: torch.Tensor,
        valid: torch.Tensor | None = None,
        mask: torch.Tensor | None = None,
    ) -> torch.Tensor:
        b, n, d = x.shape
        q = self.q(x).view(b, n, self.heads, -1).transpose(1, 2)
        k, v = self.kv(context).view(b, context.shape[1], 2, self.heads, -1).permute(2, 0, 3, 1, 4)
        if valid is not None:
            mask = valid[:, None, None, :] if mask is None else mask & valid[:, None, None, :]
        if self.short:
            scores = (q @ k.transpose(-2, -1)) * (q.shape[-1] ** -0.5)
            if mask is not None:
                scores = scores.masked_fill(~mask, float("-inf"))
            y = scores.softmax(-1) @ v
        else:
            y = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)
        return self.out(y.transpose(1, 2).reshape(b, n, d))

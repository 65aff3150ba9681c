"""The paper config's denoiser: diffusers' pretrained CogVideoX with Draw2Act's changes on top.

Draw2Act (paper Sec. III) fine-tunes CogVideoX-Fun-5B. What it changes, and
where this module makes each change:

1. The reference image enters along time: its VAE latent (one latent frame)
   comes first in the latent sequence, before the RGB video's latents
   (:meth:`Draw2ActCogVideoX.forward`).
2. RGB and depth are generated jointly in one sequence: the depth video's
   latents (the same VAE, depth as a grey video) follow the RGB latents and go
   through the same patch embedding and the same attention (``forward``). The
   positions (rotary or sin-cos) run over the whole sequence.
3. The object features (DINOv2 along the trajectory, ``conditioning``) enter
   every transformer block through the fusion block
   ``h' = h + LayerNorm(y * G) * (y * G)``, ``G = sigmoid(W_g y + b_g)``, on the
   RGB and depth tokens (:class:`FusionHooks`).

The pretrained transformer is left as diffusers built it: its parameter keys
and its ``forward`` are unchanged, the new parameters live beside it
(``object_embed``, ``fusion``) and reach its blocks through forward pre-hooks.
They start so that the model's output equals the untouched transformer's: the
fusion's LayerNorm scale starts at zero, so ``LayerNorm(m) * m`` is zero
whatever ``m`` is, and its gradient (``norm(m) * m``) is not, so it learns from
the first step. (Zero-initialising the object projection instead would zero
``m`` and with it every gradient of the fusion.)

Two departures, each forced by a checkpoint kind rather than chosen:
input channels beyond the latent's (CogVideoX-Fun InP's inpainting condition,
CogVideoX I2V's image latents) are fed zeros, since the reference image enters
along time instead; and checkpoints with learned positional embeddings
(CogVideoX-5b-I2V), or CogVideoX 1.5's temporal patches, are refused: their
positions cannot cover a sequence three videos long.
"""

from __future__ import annotations

import json
from typing import Any

import torch
from torch import nn

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.layers import FusionBlock
from d2a_bench.generator.variants import Variant


def check_transformer(transformer: Any) -> None:
    """Refuses the CogVideoX kinds whose positions cannot hold reference, RGB and depth in one sequence."""
    cfg = transformer.config
    if cfg.patch_size_t is not None:
        raise InvalidArgumentError(
            "CogVideoX 1.5 checkpoints (temporal patches) are not supported; use a CogVideoX(-Fun) 1.0 / "
            "1.1 folder such as CogVideoX-Fun-V1.1-5b-InP"
        )
    if cfg.use_learned_positional_embeddings:
        raise InvalidArgumentError(
            "this CogVideoX has learned positional embeddings for one video's frames (CogVideoX-5b-I2V); "
            "Draw2Act's sequence holds the reference, RGB and depth latents: use CogVideoX-Fun-V1.1-5b-InP "
            "or CogVideoX-5b"
        )


def transformer_config(transformer: Any) -> dict[str, Any]:
    """The transformer's architecture as plain data (its config without diffusers' bookkeeping keys),
    what a checkpoint records and a loaded folder must match."""
    return {
        k: v
        for k, v in json.loads(json.dumps(dict(transformer.config), default=str)).items()
        if not k.startswith("_")
    }


def rotary_embedding(
    transformer: Any, grid: tuple[int, int], frames: int, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor] | None:
    """The 3-D rotary position embedding of ``frames`` latent frames on a token ``grid``, as
    diffusers' CogVideoX pipeline builds it (None for checkpoints with sin-cos positions)."""
    cfg = transformer.config
    if not cfg.use_rotary_positional_embeddings:
        return None
    from diffusers.models.embeddings import get_3d_rotary_pos_embed
    from diffusers.pipelines.cogvideo.pipeline_cogvideox import get_resize_crop_region_for_grid

    p = cfg.patch_size
    crops = get_resize_crop_region_for_grid(grid, cfg.sample_width // p, cfg.sample_height // p)
    cos, sin = get_3d_rotary_pos_embed(
        embed_dim=cfg.attention_head_dim,
        crops_coords=crops,
        grid_size=grid,
        temporal_size=frames,
        device=device,
    )
    return cos, sin


class FusionHooks:
    """Runs the fusion block of block ``k`` on the video tokens before the transformer's block ``k``.

    The tokens of the current call (set by ``Draw2ActCogVideoX.forward``) are kept until the next
    call: gradient checkpointing re-runs the blocks, hooks included, during the backward pass.
    """

    def __init__(self, fusion: nn.ModuleList) -> None:
        self.fusion = fusion
        self.objects: torch.Tensor | None = None
        """(B, n_video, D) object tokens, one per video token (RGB and depth)."""
        self.video = slice(0)
        """Where the video tokens are in the block's hidden states."""

    def hook(self, k: int) -> Any:
        def pre_hook(module: nn.Module, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
            if self.objects is None:
                return None
            # Called with keywords, or positionally under gradient checkpointing.
            h = kwargs["hidden_states"] if "hidden_states" in kwargs else args[0]
            v = self.video
            fused = self.fusion[k](h[:, v], self.objects.to(h.dtype))
            h = torch.cat([h[:, : v.start], fused, h[:, v.stop :]], 1)
            if "hidden_states" in kwargs:
                return args, {**kwargs, "hidden_states": h}
            return (h, *args[1:]), kwargs

        return pre_hook


class Draw2ActCogVideoX(nn.Module):
    """A pretrained ``CogVideoXTransformer3DModel`` with the paper's conditioning.

    Predicts what the transformer predicts (the scheduler's ``prediction_type``: v or epsilon)
    for the RGB (and depth) latents, given the clean reference latent, the prompt's T5 features
    and the object features.
    """

    def __init__(self, transformer: Any, spec: Variant, object_dim: int) -> None:
        super().__init__()
        check_transformer(transformer)
        self.transformer = transformer
        self.spec = spec
        cfg = transformer.config
        inner = cfg.num_attention_heads * cfg.attention_head_dim
        p = cfg.patch_size
        self.object_embed: nn.Module | None = None
        self.fusion: nn.ModuleList | None = None
        self.hooks: FusionHooks | None = None
        if spec.object_features:
            # The object features on the latent grid -> one vector per video token.
            self.object_embed = nn.Conv3d(object_dim, inner, kernel_size=(1, p, p), stride=(1, p, p))
            blocks = [FusionBlock(inner) for _ in transformer.transformer_blocks]
            for fusion in blocks:
                nn.init.zeros_(fusion.norm.weight)  # step 0: the pretrained model's output (see above)
            self.fusion = nn.ModuleList(blocks)
            self.hooks = FusionHooks(self.fusion)
            for k, block in enumerate(transformer.transformer_blocks):
                block.register_forward_pre_hook(self.hooks.hook(k), with_kwargs=True)

    @property
    def modalities(self) -> int:
        return 2 if self.spec.depth else 1

    @property
    def latent_channels(self) -> int:
        return int(self.transformer.config.out_channels or self.transformer.config.in_channels)

    def forward(
        self,
        noisy: torch.Tensor,
        t: torch.Tensor,
        reference: torch.Tensor,
        text: torch.Tensor,
        objects: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """The transformer's prediction for the generated modalities.

        Args:
            noisy: (B, M, T, C, h, w) noisy latents of the M modalities (RGB[, depth]), T latent
                frames each (diffusers' frames-before-channels layout, VAE-scaled).
            t: (B,) diffusion timesteps.
            reference: (B, 1, C, h, w) the clean reference image's latent.
            text: (B, L, text_embed_dim) the prompt's T5 features.
            objects: (B, object_dim, T, h, w) object features on the latent grid (full variant).

        Returns:
            (B, M, T, C, h, w).
        """
        cfg = self.transformer.config
        b, m, n = noisy.shape[:3]
        h, w = noisy.shape[-2:]
        dtype = self.transformer.dtype  # float32 (bf16 through autocast) or weights loaded in bf16
        seq = torch.cat([reference, *noisy.unbind(1)], 1).to(dtype)  # (B, 1 + M T, C, h, w)
        extra = cfg.in_channels - seq.shape[2]
        if extra < 0:
            raise InvalidArgumentError(
                f"latents of {seq.shape[2]} channels for a transformer of {cfg.in_channels} input channels"
            )
        if extra:  # an inpainting / image condition the reference along time replaces
            seq = torch.cat([seq, seq.new_zeros(b, seq.shape[1], extra, h, w)], 2)
        p = cfg.patch_size
        grid = (h // p, w // p)
        if self.hooks is not None:
            if objects is None or self.object_embed is None:
                raise InvalidArgumentError("the full variant needs object features")
            y = self.object_embed(objects.to(dtype))  # (B, D, T, gh, gw)
            y = y.permute(0, 2, 3, 4, 1).flatten(1, 3)  # frame-major, row-major: the patch order
            tokens = grid[0] * grid[1]
            self.hooks.objects = y.repeat(1, m, 1)  # the same features for RGB and depth tokens
            self.hooks.video = slice(tokens, tokens * (1 + m * n))
        out = self.transformer(
            hidden_states=seq,
            encoder_hidden_states=text.to(seq.dtype),
            timestep=t,
            image_rotary_emb=rotary_embedding(self.transformer, grid, seq.shape[1], seq.device),
            return_dict=False,
        )[0]
        return out[:, 1:].reshape(b, m, n, *out.shape[2:])

    def trained_state(self) -> dict[str, torch.Tensor]:
        """The parameters training changes (what a checkpoint holds on top of the pretrained folder)."""
        return {k: v.detach() for k, v in self.named_parameters() if v.requires_grad}


def transformer_parameters(config: dict[str, Any], object_dim: int | None = None) -> int:
    """Parameters of a ``CogVideoXTransformer3DModel`` of ``config`` (a ``transformer/config.json``),
    plus the fusion blocks and object projection for ``object_dim`` object channels; computed from
    the config alone, nothing built (CogVideoX 1.0 layout: no temporal patches, no ofs embedding)."""
    heads, head_dim = config["num_attention_heads"], config["attention_head_dim"]
    d = heads * head_dim
    c_in = config.get("in_channels", 16)
    c_out = config.get("out_channels") or c_in
    t_dim = config.get("time_embed_dim", 512)
    text = config.get("text_embed_dim", 4096)
    p = config.get("patch_size", 2)
    layers = config.get("num_layers", 30)
    bias = 1 if config.get("attention_bias", True) else 0
    affine = 1 if config.get("norm_elementwise_affine", True) else 0
    patch = c_in * p * p * d + d + text * d + d
    if config.get("use_learned_positional_embeddings", False):
        frames = (config.get("sample_frames", 49) - 1) // config.get("temporal_compression_ratio", 4) + 1
        grid = (config.get("sample_height", 60) // p) * (config.get("sample_width", 90) // p)
        patch += (config.get("max_text_seq_length", 226) + frames * grid) * d
    time = d * t_dim + t_dim + t_dim * t_dim + t_dim
    norm_zero = t_dim * 6 * d + 6 * d + 2 * d  # CogVideoXLayerNormZero: modulation + its LayerNorm
    attention = 4 * (d * d + bias * d) + 2 * 2 * head_dim * affine  # q, k, v, out + q/k norms
    ff_inner = 4 * d
    ff = d * ff_inner + ff_inner + ff_inner * d + d
    block = 2 * norm_zero + attention + ff
    final = 2 * d * affine  # norm_final
    out_norm = t_dim * 2 * d + 2 * d + 2 * d  # AdaLayerNorm: modulation + its LayerNorm
    proj_out = d * p * p * c_out + p * p * c_out
    total = patch + time + layers * block + final + out_norm + proj_out
    if object_dim is not None:
        fusion = d * d + d + 2 * d  # gate + LayerNorm
        total += layers * fusion + object_dim * p * p * d + d
    return total


COGVIDEOX_FUN_5B_TRANSFORMER: dict[str, Any] = {
    "num_attention_heads": 48,
    "attention_head_dim": 64,
    "in_channels": 33,
    "out_channels": 16,
    "time_embed_dim": 512,
    "text_embed_dim": 4096,
    "num_layers": 42,
    "patch_size": 2,
    "sample_width": 90,
    "sample_height": 60,
    "sample_frames": 49,
    "max_text_seq_length": 226,
    "use_rotary_positional_embeddings": True,
    "use_learned_positional_embeddings": False,
}
"""The transformer of CogVideoX-Fun-V1.1-5b-InP as its ``config.json`` sets it (CogVideoX-5b's,
with 33 input channels: 16 latent, 16 masked-video latent, 1 mask)."""


def load_trained(model: torch.nn.Module, trained: dict[str, torch.Tensor]) -> None:
    """Puts a checkpoint's trained parameters into a model built from the pretrained folder."""
    own = dict(model.named_parameters())
    unknown = sorted(set(trained) - set(own))
    if unknown:
        raise InvalidArgumentError(
            f"the checkpoint's parameters {unknown[:3]}... are not in this model: another transformer, "
            "variant or LoRA rank"
        )
    with torch.no_grad():
        for name, value in trained.items():
            own[name].copy_(value.to(own[name].dtype))

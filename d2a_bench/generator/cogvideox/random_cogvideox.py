"""A random CogVideoX pipeline folder at toy size, laid out as a pretrained one.

For the tests and for trying ``--config paper`` end to end on a CPU: every part
is built with diffusers' and transformers' own classes and written with their
``save_pretrained``, so the real loading code reads it as it reads
CogVideoX-Fun-5B. Its videos are noise: it has never been trained.

    python -m d2a_bench.generator.cogvideox.random_cogvideox DIR
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import torch

TINY_TRANSFORMER: dict[str, Any] = {
    "num_attention_heads": 2,
    "attention_head_dim": 16,  # rotary positions split a head 4 + 6 + 6 (time, rows, columns)
    "in_channels": 5,  # one channel more than the latent's: an inpainting-style checkpoint
    "out_channels": 4,
    "time_embed_dim": 16,
    "text_embed_dim": 16,
    "num_layers": 2,
    "sample_width": 16,  # latent pixels: 128 px frames
    "sample_height": 16,
    "sample_frames": 49,
    "patch_size": 2,
    "max_text_seq_length": 24,
    "use_rotary_positional_embeddings": True,
}
WORDS = [
    "the",
    "robotic",
    "arm",
    "at",
    "blue",
    "point",
    "moves",
    "to",
    "red",
    "green",
    "yellow",
    "orange",
    "purple",
    "cyan",
    "cube",
    "can",
    "cup",
    "block",
    "picks",
    "it",
    "up",
    "and",
    "then",
    "its",
    "destination",
    "(",
    ")",
    ",",
    ".",
]


def _tokenizer() -> Any:
    from tokenizers import Tokenizer, models, normalizers, pre_tokenizers
    from transformers import PreTrainedTokenizerFast

    vocab = {"<pad>": 0, "</s>": 1, "<unk>": 2}
    for token in [*map(str, range(10)), *WORDS]:
        vocab.setdefault(token, len(vocab))
    tok = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Sequence(
        [pre_tokenizers.Whitespace(), pre_tokenizers.Digits(individual_digits=True)]
    )
    tok.normalizer = normalizers.Lowercase()
    return PreTrainedTokenizerFast(
        tokenizer_object=tok, pad_token="<pad>", eos_token="</s>", unk_token="<unk>"
    )


def save_tiny_cogvideox(root: Path, scheduler: str = "ddim") -> Path:
    """A random CogVideoX pipeline folder as diffusers lays one out (transformer, VAE, T5, ...)."""
    from diffusers import (
        AutoencoderKLCogVideoX,
        CogVideoXDDIMScheduler,
        CogVideoXDPMScheduler,
        CogVideoXTransformer3DModel,
    )
    from transformers import T5Config, T5EncoderModel

    torch.manual_seed(0)
    transformer: Any = CogVideoXTransformer3DModel(**TINY_TRANSFORMER)
    transformer.save_pretrained(root / "transformer")
    vae: Any = AutoencoderKLCogVideoX(
        block_out_channels=(4, 4, 4, 4),
        latent_channels=4,
        layers_per_block=1,
        norm_num_groups=2,
        sample_height=128,
        sample_width=128,
    )
    vae.save_pretrained(root / "vae")
    t5 = T5Config(vocab_size=64, d_model=16, d_kv=8, d_ff=32, num_layers=1, num_heads=2)
    T5EncoderModel(t5).save_pretrained(root / "text_encoder")
    _tokenizer().save_pretrained(root / "tokenizer")
    schedule = {  # CogVideoX's: v-prediction, zero terminal SNR, trailing timesteps
        "prediction_type": "v_prediction",
        "rescale_betas_zero_snr": True,
        "snr_shift_scale": 3.0,
        "timestep_spacing": "trailing",
        "beta_schedule": "scaled_linear",
        "beta_start": 0.00085,
        "beta_end": 0.012,
        "clip_sample": False,
    }
    cls: Any = CogVideoXDDIMScheduler if scheduler == "ddim" else CogVideoXDPMScheduler
    cls(**schedule).save_pretrained(root / "scheduler")
    return root


if __name__ == "__main__":
    print(save_tiny_cogvideox(Path(sys.argv[1])))

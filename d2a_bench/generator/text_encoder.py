"""Prompt encoders for the generator's cross-attention (``y_c`` in Draw2Act).

- ``offline`` (the default): no weights, nothing to download. The prompt is
  split into words, integers and punctuation; a word becomes a fixed random
  vector drawn from a hash of it, an integer a set of sinusoids of its value
  (so "40" and "41" are near, and pixel coordinates keep their geometry),
  and every token gets a sinusoidal position code. The denoiser's
  cross-attention learns to read these fixed features, as it reads a frozen T5.
- ``t5``: the paper's encoder, a T5 encoder's last hidden states, loaded from a
  local folder only (``D2A_T5_WEIGHTS`` or ``weights=``) with ``transformers``.
"""

from __future__ import annotations

import os
import re
import zlib
from pathlib import Path
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from d2a_bench.errors import D2AError, InvalidArgumentError

MAX_TOKENS = 64
_TOKEN = re.compile(r"\d+|[A-Za-z]+|[^\sA-Za-z\d]")


class PromptTokens(NamedTuple):
    features: NDArray[np.float32]
    """(MAX_TOKENS, dim) token features, zero past the prompt's end."""
    valid: NDArray[np.bool_]
    """(MAX_TOKENS,) which rows are tokens."""


class TextEncoder(Protocol):
    name: str
    dim: int

    def encode(self, prompt: str) -> PromptTokens: ...


def _sinusoids(value: float, n: int, lowest: float, highest: float) -> NDArray[np.float64]:
    """``2 n`` sin/cos features of ``value`` at angular frequencies from ``lowest`` to ``highest``."""
    omega = np.geomspace(lowest, highest, n)
    return np.concatenate([np.sin(omega * value), np.cos(omega * value)])


class OfflineTextEncoder:
    """Fixed token features: hashed words, sinusoidal integers, sinusoidal positions."""

    name = "offline"

    def __init__(self, dim: int = 64) -> None:
        if dim % 4:
            raise InvalidArgumentError("the offline text encoder's dim must be a multiple of 4")
        self.dim = dim

    def _word(self, word: str) -> NDArray[np.float64]:
        rng = np.random.default_rng(zlib.crc32(word.lower().encode()))
        return rng.standard_normal(self.dim // 2) / np.sqrt(self.dim / 2)

    def encode(self, prompt: str) -> PromptTokens:
        tokens = _TOKEN.findall(prompt)[:MAX_TOKENS]
        half = self.dim // 2
        out = np.zeros((MAX_TOKENS, self.dim), np.float32)
        for i, tok in enumerate(tokens):
            if tok.isdigit():
                # Half cycle over 256 px up to a 4-px period: coordinates to about a pixel.
                meaning = np.concatenate(
                    [self._word("<number>"), _sinusoids(float(tok), half // 2, np.pi / 256, np.pi / 2)]
                )
            else:
                meaning = np.concatenate([self._word(tok), np.zeros(half)])
            position = _sinusoids(float(i), self.dim // 2, 1.0 / MAX_TOKENS, 1.0)
            out[i] = meaning + 0.3 * position
        valid = np.zeros(MAX_TOKENS, bool)
        valid[: len(tokens)] = True
        return PromptTokens(out, valid)


class T5TextEncoder:
    """A T5 encoder from local weights (``transformers``'s ``T5EncoderModel``); nothing is downloaded."""

    name = "t5"

    def __init__(self, weights: str | Path | None = None) -> None:
        path = weights or os.environ.get("D2A_T5_WEIGHTS")
        if not path or not Path(path).is_dir():
            raise D2AError(
                "the t5 text encoder needs local weights: set D2A_T5_WEIGHTS to a folder holding a "
                "T5 encoder saved with save_pretrained (e.g. t5-v1_1-xxl), or use text_encoder=offline"
            )
        try:
            import torch
            from transformers import AutoTokenizer, T5EncoderModel
        except ImportError as exc:
            raise D2AError("the t5 text encoder needs transformers: pip install transformers") from exc
        self._torch = torch
        self.tokenizer = AutoTokenizer.from_pretrained(path, local_files_only=True)
        self.model = T5EncoderModel.from_pretrained(path, local_files_only=True).eval()
        self.dim = int(self.model.config.d_model)

    def encode(self, prompt: str) -> PromptTokens:
        ids = self.tokenizer(
            prompt, max_length=MAX_TOKENS, padding="max_length", truncation=True, return_tensors="pt"
        )
        with self._torch.no_grad():
            hidden = self.model(**ids).last_hidden_state[0]
        valid = ids["attention_mask"][0].bool().numpy()
        return PromptTokens((hidden.numpy() * valid[:, None]).astype(np.float32), valid)


def get_text_encoder(name: str, dim: int) -> TextEncoder:
    """``offline`` (features of width ``dim``) or ``t5`` (its own width)."""
    if name == "offline":
        return OfflineTextEncoder(dim)
    if name == "t5":
        return T5TextEncoder()
    raise InvalidArgumentError(f"unknown text encoder {name!r}; choose offline or t5")

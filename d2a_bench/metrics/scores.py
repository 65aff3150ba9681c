"""Scores of one evaluation: pure functions on arrays, each tested on known inputs.

Names say what a figure is. Where a figure substitutes for a published one it
says so in its name (``motion_smoothness_linear``: VBench's motion smoothness
with linear interpolation in place of the AMT-S network).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from d2a_bench.errors import InvalidArgumentError


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % by default); (0, 1) for no trials."""
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise InvalidArgumentError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # Rounding can leave the bounds a hair inside the observed rate (0.9999999999999999
    # for n of n); the interval always contains it, and the ends are exact.
    low = 0.0 if successes == 0 else min(p, max(0.0, centre - half))
    high = 1.0 if successes == n else max(p, min(1.0, centre + half))
    return low, high


def _points(a: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise InvalidArgumentError(f"{name} must be (N, 2) or (N, 3) points, got shape {arr.shape}")
    return arr[:, :2]


def trajectory_l1_px(reference: ArrayLike, observed: ArrayLike, valid: ArrayLike | None = None) -> float:
    """Mean L1 distance |dx| + |dy| [px] between two per-frame (x, y[, d]) paths.

    This is the paper's "Object Traj. Error". ``valid`` (N,) marks the frames to
    average over (e.g. where a tracker found the object); NaN when none is.
    """
    ref, obs = _points(reference, "reference"), _points(observed, "observed")
    if ref.shape != obs.shape:
        raise InvalidArgumentError(f"paths differ in length: {ref.shape[0]} vs {obs.shape[0]} frames")
    keep = np.ones(len(ref), bool) if valid is None else np.asarray(valid, bool)
    keep = keep & np.all(np.isfinite(obs), axis=1)
    if not keep.any():
        return float("nan")
    return float(np.abs(ref[keep] - obs[keep]).sum(axis=1).mean())


def _frames(video: ArrayLike) -> NDArray[np.float64]:
    v = np.asarray(video)
    if v.ndim not in (3, 4) or v.shape[0] < 2:
        raise InvalidArgumentError(f"a video is (N, H, W[, C]) with N >= 2, got shape {v.shape}")
    return v.astype(np.float64)


def temporal_flickering(video: ArrayLike, mask: ArrayLike | None = None) -> float:
    """VBench's temporal flickering: (255 - mean |frame[i+1] - frame[i]|) / 255, in [0, 1].

    ``video`` is uint8-scaled (N, H, W[, 3]). ``mask`` (N, H, W), if given,
    restricts the mean to pixels that are True in both frames of a pair (e.g.
    the background, which only a simulator knows).
    """
    v = _frames(video)
    diff = np.abs(v[1:] - v[:-1])
    if mask is None:
        return float((255.0 - diff.mean()) / 255.0)
    m = np.asarray(mask, bool)
    if m.shape != v.shape[:3]:
        raise InvalidArgumentError(f"the mask is {m.shape}, the video {v.shape[:3]}")
    pair = m[1:] & m[:-1]
    if not pair.any():
        return float("nan")
    per_pixel = diff.mean(axis=-1) if diff.ndim == 4 else diff
    return float((255.0 - per_pixel[pair].mean()) / 255.0)


def motion_smoothness_linear(video: ArrayLike) -> float:
    """VBench's motion smoothness with linear frame interpolation in place of AMT-S.

    Drops every other frame, rebuilds each dropped frame as the mean of its two
    neighbours, and scores (255 - mean |original - rebuilt|) / 255. No learned
    interpolator, hence the name: it is not comparable to VBench's published
    numbers, only across methods scored here.
    """
    v = _frames(video)
    if v.shape[0] < 3:
        raise InvalidArgumentError("motion smoothness needs at least 3 frames")
    odd = v[1:-1:2]
    rebuilt = 0.5 * (v[0:-2:2] + v[2::2])
    return float((255.0 - np.abs(odd - rebuilt[: len(odd)]).mean()) / 255.0)


def psnr(reference: ArrayLike, test: ArrayLike, data_range: float) -> float:
    """Peak signal-to-noise ratio [dB] over all elements; inf for identical inputs."""
    a, b = np.asarray(reference, np.float64), np.asarray(test, np.float64)
    if a.shape != b.shape:
        raise InvalidArgumentError(f"shapes differ: {a.shape} vs {b.shape}")
    mse = float(np.mean((a - b) ** 2))
    return float("inf") if mse == 0 else 10.0 * math.log10(data_range**2 / mse)


def _gaussian_filter(x: NDArray[np.float64], sigma: float = 1.5, radius: int = 5) -> NDArray[np.float64]:
    t = np.arange(-radius, radius + 1, dtype=np.float64)
    k = np.exp(-0.5 * (t / sigma) ** 2)
    k /= k.sum()
    pad = np.pad(x, [(0, 0)] * (x.ndim - 2) + [(radius, radius), (radius, radius)], mode="reflect")
    rows: NDArray[np.float64] = sum(  # type: ignore[assignment]
        k[i] * pad[..., i : i + x.shape[-2], :] for i in range(k.size)
    )
    return sum(k[i] * rows[..., :, i : i + x.shape[-1]] for i in range(k.size))  # type: ignore[return-value]


def ssim(reference: ArrayLike, test: ArrayLike, data_range: float) -> float:
    """Mean structural similarity (Wang et al. 2004; Gaussian window sigma 1.5, K1 0.01, K2 0.03).

    Inputs are (H, W) images or (N, H, W) stacks, scored per image and averaged.
    """
    a, b = np.asarray(reference, np.float64), np.asarray(test, np.float64)
    if a.shape != b.shape or a.ndim not in (2, 3):
        raise InvalidArgumentError(
            f"need two (H, W) or (N, H, W) arrays of one shape, got {a.shape}, {b.shape}"
        )
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    mu_a, mu_b = _gaussian_filter(a), _gaussian_filter(b)
    var_a = _gaussian_filter(a * a) - mu_a**2
    var_b = _gaussian_filter(b * b) - mu_b**2
    cov = _gaussian_filter(a * b) - mu_a * mu_b
    num = (2 * mu_a * mu_b + c1) * (2 * cov + c2)
    den = (mu_a**2 + mu_b**2 + c1) * (var_a + var_b + c2)
    return float(np.mean(num / den))

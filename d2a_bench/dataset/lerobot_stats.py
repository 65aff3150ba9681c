"""LeRobot's statistics of a feature (``meta/stats.json``, the ``stats/...`` columns of
``meta/episodes``): per episode over its frames, and pooled over episodes as LeRobot pools them.

Two departures from LeRobot's own code, both on purpose: quantiles are exact
(``numpy.quantile``) where LeRobot estimates them from histograms, and every statistic is
computed on the values LeRobot's loader returns for the feature (a visual feature's [0, 1]
floats per channel), so that a policy's normaliser describes what it is given.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)


def sample_indices(n: int) -> list[int]:
    """The frames LeRobot samples from an episode of ``n`` for visual statistics: 100 evenly
    spaced (all of them below 100), growing as n**0.75 up to 10000."""
    count = max(min(100, n), min(int(n**0.75), 10_000))
    return np.round(np.linspace(0, n - 1, count)).astype(int).tolist()


def feature_stats(values: NDArray[Any], visual: bool = False, scale: float = 1.0) -> dict[str, NDArray[Any]]:
    """One episode's statistics of one feature: per component over frames, or for a visual
    feature (N, C, H, W) per channel with shape (C, 1, 1), divided by ``scale``."""
    x = np.asarray(values, dtype=np.float64)
    if visual:
        n, c = x.shape[:2]
        flat = x.transpose(0, 2, 3, 1).reshape(-1, c)
    else:
        n = x.shape[0]
        flat = x.reshape(n, -1)
    stats = {
        "min": flat.min(axis=0),
        "max": flat.max(axis=0),
        "mean": flat.mean(axis=0),
        "std": flat.std(axis=0),
    }
    for q, value in zip(QUANTILES, np.quantile(flat, QUANTILES, axis=0), strict=True):  # one sort
        stats[f"q{round(q * 100):02d}"] = value
    shape = (-1, 1, 1) if visual else x.shape[1:] or (1,)
    out = {k: (v / scale).reshape(shape) for k, v in stats.items()}
    out["count"] = np.array([n])
    return out


def pool_stats(episodes: list[dict[str, NDArray[Any]]]) -> dict[str, NDArray[Any]]:
    """The dataset's statistics of a feature from its episodes' (LeRobot's pooling: extremes of
    the extremes, count-weighted means and quantiles, the parallel variance)."""
    counts = np.array([float(e["count"][0]) for e in episodes])
    total = counts.sum()
    w = counts.reshape(-1, *([1] * episodes[0]["mean"].ndim))
    means = np.stack([e["mean"] for e in episodes])
    mean = (means * w).sum(axis=0) / total
    var = ((np.stack([e["std"] for e in episodes]) ** 2 + (means - mean) ** 2) * w).sum(axis=0) / total
    out = {
        "min": np.min(np.stack([e["min"] for e in episodes]), axis=0),
        "max": np.max(np.stack([e["max"] for e in episodes]), axis=0),
        "mean": mean,
        "std": np.sqrt(var),
        "count": np.array([int(total)]),
    }
    for q in (k for k in episodes[0] if k.startswith("q")):
        out[q] = (np.stack([e[q] for e in episodes]) * w).sum(axis=0) / total
    return out


def jsonable(stats: dict[str, dict[str, NDArray[Any]]]) -> dict[str, dict[str, Any]]:
    return {k: {s: np.asarray(v).tolist() for s, v in d.items()} for k, d in stats.items()}

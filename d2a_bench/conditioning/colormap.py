"""A perceptually uniform colormap (viridis) without matplotlib."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

# Viridis sampled at 0, 0.1, ..., 1 (matplotlib's values), interpolated linearly
# in between.
_VIRIDIS_ANCHORS = np.array(
    [
        [0.267004, 0.004874, 0.329415],
        [0.282623, 0.140926, 0.457517],
        [0.253935, 0.265254, 0.529983],
        [0.206756, 0.371758, 0.553117],
        [0.163625, 0.471133, 0.558148],
        [0.127568, 0.566949, 0.550556],
        [0.134692, 0.658636, 0.517649],
        [0.266941, 0.748751, 0.440573],
        [0.477504, 0.821444, 0.318195],
        [0.741388, 0.873449, 0.149561],
        [0.993248, 0.906157, 0.143936],
    ]
)
_T = np.linspace(0.0, 1.0, len(_VIRIDIS_ANCHORS))


def depth_colour(d: NDArray[np.floating] | float) -> NDArray[np.float64]:
    """RGB in [0, 1] for relative depth d in [0, 1] (0 = nearest = dark purple, 1 = yellow)."""
    d = np.clip(np.asarray(d, dtype=np.float64), 0.0, 1.0)
    return np.stack([np.interp(d, _T, _VIRIDIS_ANCHORS[:, k]) for k in range(3)], axis=-1)


def depth_colour_u8(d: NDArray[np.floating] | float) -> NDArray[np.uint8]:
    return np.round(depth_colour(d) * 255).astype(np.uint8)

"""The conditioning schemes the generator can be trained with: one file each, registered here.

The seed baselines' conditioning schemes (``tora-sim`` ...) are re-implementations on the
tiny U-Net, registered twice: as the baseline makes it (RGB only, the paper's protocol) and with
depth generated alongside (``-rgbd``, equal modality with ``full``).

To add one, write ``variants/<name>.py`` defining
``VARIANT = Variant(name=..., ...)`` (a subclass of :class:`Variant` where a flag is not enough),
and add it to the tuple below; ``train-generator --variant <name>`` then trains it, and
``--method ours --method-option variant=<name>`` scores it.
"""

from __future__ import annotations

from dataclasses import replace

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.variants import (
    draganything_sim,
    first_frame,
    first_frame_depth,
    full,
    full_displacement,
    levitor_sim,
    motionctrl_sim,
    point,
    tora_sim,
    trajectory_2d,
    trajectory_3d,
)
from d2a_bench.generator.variants.base import Variant, strip_coordinates


def with_depth(variant: Variant) -> Variant:
    """A baseline's scheme with the depth video generated alongside (the equal-modality protocol)."""
    return replace(variant, name=f"{variant.name}-rgbd", depth=True, label=f"{variant.label} + depth")


_ABLATIONS = (first_frame, first_frame_depth, point, trajectory_2d, trajectory_3d, full)
_BASELINES = tuple(m.VARIANT for m in (tora_sim, motionctrl_sim, draganything_sim, levitor_sim))

_BEYOND = (full_displacement.VARIANT,)

VARIANTS: dict[str, Variant] = {
    v.name: v for v in (*(m.VARIANT for m in _ABLATIONS), *_BASELINES, *map(with_depth, _BASELINES), *_BEYOND)
}
"""The registry: the paper's ablations weakest first (its tables' order; ``full`` is Draw2Act),
then the seed baselines' schemes, RGB and ``-rgbd``, then the schemes beyond the paper
(``full-displacement``: ``full`` with the displacement maps)."""


def get_variant(name: str) -> Variant:
    if name not in VARIANTS:
        raise InvalidArgumentError(f"unknown generator variant {name!r}; choose one of {', '.join(VARIANTS)}")
    return VARIANTS[name]


__all__ = ["VARIANTS", "Variant", "get_variant", "strip_coordinates"]

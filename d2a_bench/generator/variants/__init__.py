"""The conditioning schemes the generator can be trained with: one file each, registered here.

To add one (say a seed baseline's own conditioning), write ``variants/<name>.py`` defining
``VARIANT = Variant(name=..., ...)`` (a subclass of :class:`Variant` where a flag is not enough),
and add it to the tuple below; ``train-generator --variant <name>`` then trains it, and
``--method ours --method-option variant=<name>`` scores it.
"""

from __future__ import annotations

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.generator.variants import (
    first_frame,
    first_frame_depth,
    full,
    point,
    trajectory_2d,
    trajectory_3d,
)
from d2a_bench.generator.variants.base import Variant, strip_coordinates

VARIANTS: dict[str, Variant] = {
    module.VARIANT.name: module.VARIANT
    for module in (first_frame, first_frame_depth, point, trajectory_2d, trajectory_3d, full)
}
"""The registry, weakest conditioning first (the order of the paper's tables); ``full`` is Draw2Act."""


def get_variant(name: str) -> Variant:
    if name not in VARIANTS:
        raise InvalidArgumentError(f"unknown generator variant {name!r}; choose one of {', '.join(VARIANTS)}")
    return VARIANTS[name]


__all__ = ["VARIANTS", "Variant", "get_variant", "strip_coordinates"]

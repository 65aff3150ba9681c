"""``tora-sim``: Tora's trajectory conditioning, re-implemented on the tiny U-Net (not Tora itself).

Tora (Zhang et al., 2024) turns a drawn trajectory into per-frame displacement maps (the sparse
step between consecutive points, Gaussian-filtered into dense flow), encodes them into motion
features and injects them into every block of its video DiT through adaptive normalisation (its
motion-guidance fuser); it is prompted with text and generates RGB.
"""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="tora-sim",
    reference="first_frame",
    depth=False,
    object_features=False,
    coordinates_in_prompt=False,
    label="Tora's conditioning, re-implemented (tora-sim)",
    control="displacement",
    injection="adaptive-norm",
    reimplements="Tora",
)

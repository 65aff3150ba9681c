"""``first-frame-depth``: The first frame and a prompt without coordinates, RGB and depth co-generated."""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="first-frame-depth",
    reference="first_frame",
    depth=True,
    object_features=False,
    coordinates_in_prompt=False,
    label="first frame, RGB + depth",
)

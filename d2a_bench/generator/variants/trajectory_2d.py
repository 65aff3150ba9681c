"""``trajectory-2d``: The points and an uncoloured trajectory line drawn on the first frame."""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="trajectory-2d",
    reference="trajectory_2d",
    depth=True,
    object_features=False,
    coordinates_in_prompt=True,
    label="2-D trajectory image",
)

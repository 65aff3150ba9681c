"""``point``: The first frame with the start and end points drawn, and the prompt's coordinates."""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="point",
    reference="point_frame",
    depth=True,
    object_features=False,
    coordinates_in_prompt=True,
    label="point image",
)

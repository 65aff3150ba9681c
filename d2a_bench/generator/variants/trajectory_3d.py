"""``trajectory-3d``: The trajectory line colour-coded by relative depth (the paper's reference image)."""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="trajectory-3d",
    reference="trajectory_3d",
    depth=True,
    object_features=False,
    coordinates_in_prompt=True,
    label="3-D trajectory image",
)

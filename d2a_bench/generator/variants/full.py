"""``full``: Draw2Act: the 3-D trajectory image and the object's features propagated along the trajectory."""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="full",
    reference="trajectory_3d",
    depth=True,
    object_features=True,
    coordinates_in_prompt=True,
    label="3-D trajectory + object features (full)",
)

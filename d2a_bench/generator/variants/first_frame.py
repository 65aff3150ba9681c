"""``first-frame``: The image-to-video baseline: the first frame and a prompt without coordinates."""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="first-frame",
    reference="first_frame",
    depth=False,
    object_features=False,
    coordinates_in_prompt=False,
    label="first frame RGB (I2V)",
)

"""``motionctrl-sim``: MotionCtrl's object motion control, re-implemented on the tiny U-Net (not
MotionCtrl itself).

MotionCtrl's object motion control module (Wang et al., 2024) draws each trajectory as
per-frame displacement maps, Gaussian-filtered, and passes them through a small convolutional
encoder whose multi-scale features are added to the denoising U-Net's encoder features; it is
prompted with text and generates RGB.
"""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="motionctrl-sim",
    reference="first_frame",
    depth=False,
    object_features=False,
    coordinates_in_prompt=False,
    label="MotionCtrl's object motion control, re-implemented (motionctrl-sim)",
    control="displacement",
    injection="adapter",
    reimplements="MotionCtrl",
)

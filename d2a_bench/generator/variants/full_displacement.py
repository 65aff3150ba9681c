"""``full-displacement``: ``full`` with MotionCtrl's displacement maps added (beyond the paper).

On ``standard`` the displacement-map schemes (``tora-sim``, ``motionctrl-sim``) replayed 97/100
against ``full``'s 90 (issue 29): the per-frame step of the path, given as dense maps, made the
arm the most precise of all rows, while ``full``'s object features kept the object in the video.
This scheme gives the denoiser both: ``full``'s 3-D trajectory image, prompt and object features,
and the displacement maps through MotionCtrl's adapter (its features added to the encoder's as
each down level starts). The adapter is chosen over Tora's adaptive normalisation, which scored the
same on ``standard``, because it adds to the features rather than rescaling those the object
fusion reads.
"""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="full-displacement",
    reference="trajectory_3d",
    depth=True,
    object_features=True,
    coordinates_in_prompt=True,
    label="3-D trajectory + object features + displacement maps (full-displacement, beyond the paper)",
    control="displacement",
    injection="adapter",
)

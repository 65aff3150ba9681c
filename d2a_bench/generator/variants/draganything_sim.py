"""``draganything-sim``: DragAnything's entity conditioning, re-implemented on the tiny U-Net (not
DragAnything itself).

DragAnything (Wu et al., 2024) pools the first frame's diffusion features inside the entity's
mask into one entity representation, places it at the trajectory's point in every frame with a
2-D Gaussian, adds the Gaussian heat map, and feeds both through a ControlNet-style encoder whose
zero-initialised residuals join the U-Net; it takes no text and generates RGB. Here the
features are the tiny denoiser's own latents of the first frame (its analogue of the diffusion
features), pooled inside the mask.
"""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="draganything-sim",
    reference="first_frame",
    depth=False,
    object_features=False,
    coordinates_in_prompt=False,
    label="DragAnything's entity conditioning, re-implemented (draganything-sim)",
    text=False,
    control="entity",
    injection="controlnet",
    reimplements="DragAnything",
)

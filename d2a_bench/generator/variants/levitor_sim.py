"""``levitor-sim``: LeviTor's depth-aware control points, re-implemented on the tiny U-Net (not
LeviTor itself).

LeviTor (Wang et al., 2025) clusters the object mask into control points with K-means, gives
each its relative depth, and renders them per frame as depth-valued point maps that a
ControlNet-style encoder reads; it takes no text and generates RGB. Here the points move with
the case's one (centre) trajectory, their depth shifted by its depth change.
"""

from d2a_bench.generator.variants.base import Variant

VARIANT = Variant(
    name="levitor-sim",
    reference="first_frame",
    depth=False,
    object_features=False,
    coordinates_in_prompt=False,
    label="LeviTor's depth-aware control points, re-implemented (levitor-sim)",
    text=False,
    control="depth-points",
    injection="controlnet",
    reimplements="LeviTor",
)

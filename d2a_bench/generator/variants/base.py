"""What a conditioning scheme is: which of a case's inputs the denoiser sees, and how.

A scheme answers three questions about a :class:`~d2a_bench.conditioning.case.Case`: which image
is the reference frame, what the prompt says, and whether the object's features along the
trajectory and the depth video take part. The shared conditioning code
(``generator.conditioning.case_conditions``) asks them; both backbones consume the answers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from d2a_bench.conditioning.case import Case

_POINT = re.compile(r" (at|to) (blue|red|green) point \(\d+, \d+\)")


def strip_coordinates(prompt: str) -> str:
    """The prompt without its pixel coordinates (for the variants that see no point information).

    "The robotic arm at blue point (64, 20) moves to the red cube at red point (40, 90), ..."
    becomes "The robotic arm moves to the red cube, ...".
    """
    return _POINT.sub(lambda m: "" if m.group(1) == "at" else " to its destination", prompt)


@dataclass(frozen=True)
class Variant:
    """One conditioning scheme (the paper's Tables 2-3 ablations are the shipped ones).

    A scheme that needs more than a flag (e.g. a seed baseline's own trajectory drawing) subclasses
    this and overrides :meth:`reference_image` or :meth:`prompt`; the flags stay what the networks
    read (``depth`` sets the modalities, ``object_features`` the fusion block)."""

    name: str
    """The ``--variant`` it is chosen by, and the shipped checkpoint's file name."""
    reference: str
    """Key of ``Case.references``: the image encoded as the reference-frame latent."""
    depth: bool
    """Co-generate the depth video (the "multimodal" rows)."""
    object_features: bool
    """Fuse the object features propagated along the trajectory into every block."""
    coordinates_in_prompt: bool
    """Keep the prompt's pixel coordinates (the first-frame rows see no point information)."""
    label: str
    """How tables and model cards name it."""

    def reference_image(self, case: Case) -> NDArray[np.uint8]:
        """(H, W, 3) the image the denoiser gets as its reference frame."""
        return case.references[self.reference]

    def prompt(self, case: Case) -> str:
        """The text the denoiser is prompted with."""
        return case.prompt if self.coordinates_in_prompt else strip_coordinates(case.prompt)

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

CONTROLS = {
    "displacement": 2,  # dx, dy of the trajectory's step, Gaussian-spread (Tora, MotionCtrl)
    "entity": 1,  # a Gaussian heat map at the point, plus the entity's features (DragAnything)
    "depth-points": 2,  # K-means control points with their relative depth, and presence (LeviTor)
}
"""Control map kinds and their channels (``entity`` adds the latent channels: the features)."""

INJECTIONS = ("adaptive-norm", "adapter", "controlnet")
"""``adaptive-norm``: a scale and shift of the features at every level (Tora's motion-guidance
fuser); ``adapter``: multi-scale features added to the encoder's (MotionCtrl's object motion
control module); ``controlnet``: an encoder whose zero-initialised residuals are added to the
skip connections and the middle (DragAnything, LeviTor)."""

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
    text: bool = True
    """Prompted at all (DragAnything and LeviTor take no text: their U-Net has no prompt attention)."""
    control: str | None = None
    """Per-frame control maps a control network reads (``CONTROLS``; the seed baselines' way to
    take a trajectory, ``conditioning.motion_maps``); None: none (the paper's own variants)."""
    injection: str | None = None
    """How the control network's features enter the U-Net (``INJECTIONS``), with ``control``."""
    reimplements: str | None = None
    """The published method whose conditioning this re-implements (never the method itself)."""

    def __post_init__(self) -> None:
        if (self.control is None) != (self.injection is None):
            raise ValueError(f"variant {self.name}: control and injection go together")
        if self.control is not None and self.control not in CONTROLS:
            raise ValueError(f"variant {self.name}: unknown control {self.control!r}")
        if self.injection is not None and self.injection not in INJECTIONS:
            raise ValueError(f"variant {self.name}: unknown injection {self.injection!r}")

    def reference_image(self, case: Case) -> NDArray[np.uint8]:
        """(H, W, 3) the image the denoiser gets as its reference frame."""
        return case.references[self.reference]

    def prompt(self, case: Case) -> str:
        """The text the denoiser is prompted with ("" for a variant without text)."""
        if not self.text:
            return ""
        return case.prompt if self.coordinates_in_prompt else strip_coordinates(case.prompt)

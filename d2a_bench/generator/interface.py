"""What every generator pipeline offers, whichever backbone it samples with.

Both backbones (the tiny config's video U-Net, ``unet.pipeline_unet.Draw2ActPipeline``, and the paper
config's CogVideoX, ``cogvideox.pipeline_cogvideox.CogVideoXDraw2ActPipeline``) satisfy
:class:`GeneratorPipeline`; ``load_generator``, validation during training and ``--method
ours`` are typed on it, so that neither needs to know which backbone it holds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    import torch

    from d2a_bench.conditioning.case import Case
    from d2a_bench.generator.conditioning import Conditions
    from d2a_bench.generator.configuration_generator import GeneratorConfig
    from d2a_bench.precision import Precision
    from d2a_bench.video import Video


@runtime_checkable
class GeneratorPipeline(Protocol):
    """A trained generator ready to make videos: conditions -> latents -> video."""

    config: GeneratorConfig
    """The generator's config (``--method ours`` may replace it, e.g. its sampler steps)."""
    precision: Precision
    """What the denoiser computes in on its device (``d2a_bench.precision``)."""

    @property
    def device(self) -> torch.device:
        """Where the networks are; conditions and outputs stay on the CPU."""
        ...

    def to(self, device: torch.device | str) -> GeneratorPipeline:
        """Moves the networks, and resolves the precision again for the new device."""
        ...

    def condition_tensors(self, conditions: list[Conditions]) -> dict[str, torch.Tensor | None]:
        """The denoiser's conditioning inputs for a batch of cases."""
        ...

    def sample_latents(
        self, cond: dict[str, torch.Tensor | None], generator: torch.Generator
    ) -> torch.Tensor:
        """(B, M, ...) latents sampled for the conditions, on the CPU."""
        ...

    def decode_video(self, latents: torch.Tensor, case: Case) -> Video:
        """One case's latents (M, ...) -> its video, frame 0 the case's own."""
        ...

    def generate(self, case: Case, seed: int = 0) -> Video:
        """One video for ``case``; ``seed`` fixes the sampler's noise."""
        ...

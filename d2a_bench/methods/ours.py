"""``ours``: the Draw2Act generator trained here (``d2a_bench.generator``), any of its variants."""

from __future__ import annotations

from typing import Any

from d2a_bench.conditioning.case import Case
from d2a_bench.errors import InvalidArgumentError
from d2a_bench.methods.base import MethodError, Video, VideoGenerator, int_option


class Ours(VideoGenerator):
    """Options: ``variant`` (``full`` by default, an ablation of ``generator.VARIANTS`` or a seed
    baseline's conditioning re-implemented on the same backbone, ``tora-sim`` ...),
    ``checkpoint`` (default: the shipped checkpoint of that variant), ``steps`` (sampler steps),
    ``seed`` (sampler noise; the case's index is added), ``threads`` (torch threads per worker),
    ``device`` (``cpu``, the default, or ``cuda``: the paper config's generator wants a GPU) and
    ``dtype`` (``auto``, the default: bfloat16 autocast only where the device computes it
    natively, else float32; ``float32`` or ``bfloat16`` force it; see ``d2a_bench.precision``).
    The two dtypes give slightly different videos, so the dtype that ran is part of
    :meth:`config` (the video cache and a run folder's identity)."""

    name = "ours"

    def __init__(
        self,
        variant: str = "full",
        checkpoint: str | None = None,
        steps: str | int | None = None,
        seed: str | int = 0,
        threads: str | int = 1,
        device: str = "cpu",
        dtype: str = "auto",
    ) -> None:
        from dataclasses import replace

        from d2a_bench.generator.checkpoint import resolve_generator
        from d2a_bench.generator.factory import load_generator
        from d2a_bench.generator.variants import get_variant

        spec = get_variant(variant)
        threads = int_option("ours", "threads", threads, minimum=1)
        seed = int_option("ours", "seed", seed, minimum=0)
        steps = None if steps is None else int_option("ours", "steps", steps, minimum=1)
        self.checkpoint = resolve_generator(checkpoint or variant)
        self.pipeline = load_generator(checkpoint or variant, threads=threads, dtype=dtype)
        if self.pipeline.config.variant != variant:
            raise InvalidArgumentError(
                f"{self.checkpoint} is a {self.pipeline.config.variant!r} generator, not {variant!r}"
            )
        if steps is not None:
            self.pipeline.config = replace(self.pipeline.config, sample_steps=steps)
        if device != "cpu":
            import torch

            if device.startswith("cuda") and not torch.cuda.is_available():
                raise InvalidArgumentError(f"the ours method's device={device}, but torch sees no GPU")
            self.pipeline.to(device)
        self.variant = variant
        self.seed = seed
        self.outputs_depth = spec.depth  # type: ignore[misc]
        size = "paper (CogVideoX)" if self.pipeline.config.cogvideox is not None else "tiny"
        # A seed baseline's scheme on our backbone is a re-implementation, never Draw2Act nor the baseline.
        family = f"Draw2Act {size}," if spec.reimplements is None else f"the {size} U-Net with"
        self.label = f"ours: {family} {spec.label}"  # type: ignore[misc]

    def config(self) -> dict[str, Any]:
        from d2a_bench.generator.checkpoint import file_digest

        return {
            "variant": self.variant,
            "checkpoint": file_digest(self.checkpoint),
            "steps": self.pipeline.config.sample_steps,
            "seed": self.seed,
            "dtype": self.pipeline.precision.dtype,
        }

    def compute(self) -> dict[str, Any]:
        return self.pipeline.precision.record()

    def generate(self, case: Case, truth: Video | None = None) -> Video:
        size = self.pipeline.config.image_size
        if (case.height, case.width) != (size, size):
            raise MethodError(
                f"this generator makes {size}x{size} videos; the case is {case.width}x{case.height}"
            )
        if case.n_frames != self.pipeline.config.frames:
            raise MethodError(
                f"this generator makes {self.pipeline.config.frames} frames; the case has {case.n_frames}"
            )
        index = int(case.case_id.rsplit("_", 1)[-1]) if case.case_id.rsplit("_", 1)[-1].isdigit() else 0
        return self.pipeline.generate(case, seed=self.seed + index)

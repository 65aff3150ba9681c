"""The ``Case`` record: everything a method may see, and nothing of the simulator."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from d2a_bench.conditioning.reference import reference_variants
from d2a_bench.conditioning.trajectory_ops import check_trajectory
from d2a_bench.config import DepthConfig
from d2a_bench.episode import Episode
from d2a_bench.errors import InvalidArgumentError


@dataclass(frozen=True, eq=False)
class Case:
    """One benchmark input: a method generates a video from this alone.

    Pixel and depth conventions are docs/design.md's (see
    :data:`d2a_bench.episode.TRAJECTORY_CONVENTIONS`).
    """

    case_id: str
    env_id: str
    first_rgb: NDArray[np.uint8]
    """(H, W, 3) first frame."""
    first_depth_m: NDArray[np.float32]
    """(H, W) first planar depth frame [m]."""
    mask: NDArray[np.bool_]
    """(H, W) manipulated object in the first frame."""
    prompt: str
    trajectory: NDArray[np.float64]
    """(N, 3) q = (x [px], y [px], d), one point per frame to generate."""
    references: Mapping[str, NDArray[np.uint8]]
    """Reference images by variant name (:data:`~d2a_bench.conditioning.reference.VARIANTS`)."""
    intrinsics: NDArray[np.float64]
    """(3, 3) camera matrix K [px]."""
    n_frames: int
    fps: float
    depth_near_m: float
    depth_far_m: float
    object_name: str
    """Colour and noun, as the prompt names the object ("red cube")."""

    @property
    def width(self) -> int:
        return int(self.first_rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.first_rgb.shape[0])

    @property
    def depth(self) -> DepthConfig:
        return DepthConfig(self.depth_near_m, self.depth_far_m)

    def __post_init__(self) -> None:
        h, w = self.first_rgb.shape[:2]
        if self.first_rgb.shape != (h, w, 3) or self.first_rgb.dtype != np.uint8:
            raise InvalidArgumentError(f"first_rgb must be (H, W, 3) uint8, got {self.first_rgb.shape}")
        if self.first_depth_m.shape != (h, w) or self.mask.shape != (h, w):
            raise InvalidArgumentError("first_depth_m and mask must match the first frame's size")
        if not self.mask.any():
            raise InvalidArgumentError(f"case {self.case_id}: the object mask is empty")
        check_trajectory(self.trajectory, n_frames=self.n_frames, size=(w, h))


@dataclass(frozen=True)
class CaseReplay:
    """What the harness keeps to replay a case; never handed to a method."""

    case_id: str
    env_id: str
    seed: int
    expert_success: bool


def case_from_episode(episode: Episode, case_id: str) -> tuple[Case, CaseReplay]:
    """The case of an expert episode: its first frame, mask, prompt and trajectory.

    The trajectory is the expert's ground-truth object path, as in the paper.
    """
    depth = DepthConfig(episode.depth_near_m, episode.depth_far_m)
    references = reference_variants(episode.rgb[0], episode.depth_m[0], episode.trajectory, depth)
    case = Case(
        case_id=case_id,
        env_id=episode.env_id,
        first_rgb=episode.rgb[0].copy(),
        first_depth_m=episode.depth_m[0].copy(),
        mask=episode.mask[0].copy(),
        prompt=episode.prompt,
        trajectory=episode.trajectory.copy(),
        references=references,
        intrinsics=episode.intrinsics.copy(),
        n_frames=episode.n_frames,
        fps=episode.fps,
        depth_near_m=episode.depth_near_m,
        depth_far_m=episode.depth_far_m,
        object_name=f"{episode.object.colour} {episode.object.noun}",
    )
    return case, CaseReplay(case_id, episode.env_id, episode.seed, episode.success)

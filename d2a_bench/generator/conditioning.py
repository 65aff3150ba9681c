"""What the generator is conditioned on, built from a ``Case`` alone (training and inference alike)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from d2a_bench.camera import relative_depth
from d2a_bench.conditioning.case import Case
from d2a_bench.conditioning.motion_maps import (
    depth_point_maps,
    displacement_maps,
    mask_sigma,
    point_heat_maps,
)
from d2a_bench.conditioning.object_features import ObjectEncoder, ObjectTrack, get_encoder, object_track
from d2a_bench.generator.configuration_generator import GeneratorConfig


@dataclass(frozen=True, eq=False)
class Conditions:
    """One case's conditioning, before any network."""

    reference: NDArray[np.uint8]
    """(H, W, 3) reference image (the variant's: first frame, point, 2-D or 3-D trajectory image)."""
    prompt: str
    object_track: ObjectTrack | None
    """The object's features along the trajectory, one time step per generated frame (U-Net) or
    latent frame (CogVideoX), on the latent grid, kept sparse; None for variants without them."""
    first_rgb: NDArray[np.uint8]
    """(H, W, 3) the case's first frame, the base the denoiser's output is added to."""
    first_depth: NDArray[np.float32]
    """(H, W) the first depth frame, relative (the config's near/far) in [0, 1]."""
    control: NDArray[np.float32] | None = None
    """(channels, N - 1, g, g) the variant's control maps (``conditioning.motion_maps``) on the
    latent grid, None for the variants without; ``entity`` maps are the heat map alone here."""
    mask_cells: NDArray[np.float32] | None = None
    """(g, g) the share of each latent cell the object covers (``entity``: where its features
    are pooled)."""

    @property
    def object_features(self) -> NDArray[np.float32] | None:
        """(C, n, h, w) the dense ``y_dino`` of :attr:`object_track` (rendered on each access)."""
        return None if self.object_track is None else self.object_track.dense()


def object_encoder(config: GeneratorConfig) -> ObjectEncoder:
    if config.object_encoder == "patch-projection":
        return get_encoder("patch-projection", dim=config.object_dim)
    return get_encoder(config.object_encoder)


def case_conditions(case: Case, config: GeneratorConfig, encoder: ObjectEncoder | None = None) -> Conditions:
    """The conditions of ``case`` for the variant of ``config``."""
    spec = config.spec
    prompt = spec.prompt(case)
    track = None
    if spec.object_features:
        size = config.object_grid
        # The U-Net generates frames 1 .. N-1, so its features cover those frames only; CogVideoX's
        # latent frames start with frame 0's (latent k ends at frame 4k: the k-th of 0, 4, 8 ...).
        traj = case.trajectory[config.first_object_frame :]
        track = object_track(
            case.first_rgb,
            case.mask,
            traj,
            encoder or object_encoder(config),
            latent_size=(size, size),
            latent_frames=config.object_frames,
        )
    near, far = config.depth_near_m, config.depth_far_m
    first_depth = np.clip((case.first_depth_m - near) / (far - near), 0.0, 1.0).astype(np.float32)
    control, cells = None, None
    if spec.control is not None:
        grid, frame = config.object_grid, (case.width, case.height)
        if spec.control == "displacement":
            control = displacement_maps(case.trajectory, frame, grid)
        elif spec.control == "entity":
            control = point_heat_maps(case.trajectory, frame, grid, mask_sigma(case.mask, grid))
            m = case.mask.astype(np.float32)
            cells = m.reshape(grid, case.height // grid, grid, case.width // grid).mean((1, 3))
        else:
            # The case's d is relative to the case's near/far: the point maps take the first depth
            # frame in the same terms.
            rel = relative_depth(case.first_depth_m, case.depth)
            control = depth_point_maps(case.trajectory, case.mask, rel, grid)
    return Conditions(spec.reference_image(case), prompt, track, case.first_rgb, first_depth, control, cells)

"""The names of the per-case figures: what ``results.json`` averages and ``benchmarks.yaml`` may bound.

The metrics (``scores``, ``tracker``, ``consistency``) compute them; the evaluation report
averages them over a run's cases; the suites check bounds on them. Kept here, below all
three, so that none of them imports another for a list of names.
"""

from __future__ import annotations

MEAN_FIELDS = (
    "traj_l1_px",
    "traj_l1_norm",
    "replay_traj_l1_px",
    "tracker_found",
    "flicker",
    "flicker_background",
    "motion_smoothness_linear",
    "depth_ssim",
    "depth_psnr_db",
    "subject_consistency_dinov2",
    "background_consistency_clip",
)
"""Per-case figures that ``results.json`` reports as their mean over the cases that have them.
The last two need local DINOv2 / CLIP weights and are None without them."""

"""The object's path figures of one case: in the video (tracked, lifted with the video's depth)
and in the replay (the simulator's), against the case's trajectory; and which object moved.

Every key these functions return is a :mod:`d2a_bench.metrics.figures` entry.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from d2a_bench.metrics.identity_tracker import IdentityTrack
from d2a_bench.metrics.paths import lift, path_figures
from d2a_bench.metrics.scores import trajectory_l1_px
from d2a_bench.trajectory import depth_at

MOVED_PX = 8.0
"""How far [px] a tracked object must end from where it started to count as moved (an object
is 9-20 px across at 128x128; a place is 30 px away or more)."""
HELD_SHARE = 0.5
"""A first-frame place is held while at least this share of it shows the object's colour (of what
it showed in frame 0). Measured on look-alikes (issue 46): at the video's end the object's own
place holds 0-0.12 of it in ground truth, 0-0.25 in the shipped generator's videos, 0.84-1.07
(10th percentile up) where the expert moved a copy instead."""
VIDEO_TRAJECTORY_KEYS = (
    "traj_l1_px",
    "traj_l1_norm",
    "traj_hsd_px",
    "traj_ndtw_px",
    "traj3d_l1_m",
    "traj_depth_err_m",
    "traj3d_hsd_m",
    "traj3d_ndtw_m",
    "traj3d_hsd_score",
    "traj3d_ndtw_score",
)
"""What :func:`video_path_figures` returns (None where it cannot say)."""


def reference_z_m(trajectory: NDArray[np.float64], near_m: float, far_m: float) -> NDArray[np.float64]:
    """Planar depth [m] of the case trajectory's relative depth ``d``."""
    return near_m + np.asarray(trajectory, np.float64)[:, 2] * (far_m - near_m)


def _object_z_m(track: IdentityTrack, depth_m: NDArray[np.floating]) -> NDArray[np.float64]:
    """The object's planar depth [m] in every frame of a depth video: read where the tracker saw
    it (as the case's ``d`` is read: at the mask centre, else the mask's median), interpolated
    between those frames."""
    n = len(track.found)
    z = np.full(n, np.nan)
    for t in np.flatnonzero(track.found):
        x, y = track.points[t]
        z[t] = depth_at(track.pixels[t], depth_m[t], float(x), float(y))
    seen = np.flatnonzero(np.isfinite(z))
    return np.interp(np.arange(n), seen, z[seen])


def absent_reason(track: IdentityTrack) -> str | None:
    """Why a video has no trajectory figures (None: it has them)."""
    if not track.found[1:].any():
        return f"the object was not found in any frame after the first (of {len(track.found)})"
    return None


def video_path_figures(
    trajectory: NDArray[np.float64],
    track: IdentityTrack,
    depth_m: NDArray[np.floating] | None,
    intrinsics: NDArray[np.float64],
    near_m: float,
    far_m: float,
    width: int,
) -> dict[str, Any]:
    """The tracked object's path against the case's trajectory (N, 3) q = (x, y, d).

    2-D figures for every video; 3-D ones, from the video's own depth lifted with the
    intrinsics, only for a depth video (never from the case's depth or the simulator's). A video
    whose object is never found after the first frame gets None for every figure and the
    reason under ``trajectory_absent``.
    """
    out: dict[str, Any] = dict.fromkeys(VIDEO_TRAJECTORY_KEYS)
    out["tracker_found"] = float(track.found.mean())
    out["trajectory_absent"] = absent_reason(track)
    if out["trajectory_absent"] is not None:
        return out
    l1 = trajectory_l1_px(trajectory, track.points, track.found)
    out.update(traj_l1_px=l1, traj_l1_norm=l1 / width)
    out.update(path_figures("traj", trajectory[:, :2], track.points, "px"))
    if depth_m is None:
        return out
    z_ref = reference_z_m(trajectory, near_m, far_m)
    z = _object_z_m(track, depth_m)
    ref3 = lift(trajectory[:, :2], z_ref, intrinsics)
    obs3 = lift(track.points, z, intrinsics)
    f = track.found
    out["traj3d_l1_m"] = float(np.abs(ref3[f] - obs3[f]).sum(axis=1).mean())
    out["traj_depth_err_m"] = float(np.abs(z_ref[f] - z[f]).mean())
    out.update(path_figures("traj3d", ref3, obs3, "m"))
    return out


def replay_path_figures(
    trajectory: NDArray[np.float64],
    replay_px: NDArray[np.float64],
    demo_pos_m: NDArray[np.float64],
    replay_pos_m: NDArray[np.float64],
    T_world_cam: NDArray[np.float64],
) -> dict[str, Any]:
    """The replayed object's path (the simulator's) against the case: its projected centre
    against the trajectory in the image, its centre against the demonstration's in 3-D (the
    camera frame, so that L1 reads as the video's does)."""
    out: dict[str, Any] = {"replay_traj_l1_px": trajectory_l1_px(trajectory, replay_px)}
    out.update(path_figures("replay_traj", trajectory[:, :2], replay_px, "px"))
    rot, origin = np.asarray(T_world_cam)[:3, :3], np.asarray(T_world_cam)[:3, 3]
    demo = (np.asarray(demo_pos_m) - origin) @ rot
    rep = (np.asarray(replay_pos_m) - origin) @ rot
    out["replay_traj3d_l1_m"] = float(np.abs(demo - rep).sum(axis=1).mean())
    out.update(path_figures("replay_traj3d", demo, rep, "m"))
    return out


def _end(points: NDArray[np.float64], found: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Where a track ends: the median of its last three found positions (against a stray frame)."""
    seen = np.flatnonzero(found)
    return np.asarray(np.median(points[seen[-3:]], axis=0))


def wrong_object_moved(
    track: IdentityTrack, moved_px: float = MOVED_PX, held_share: float = HELD_SHARE
) -> bool | None:
    """Whether the video moved a copy of the object instead of it: the object's first-frame place
    still shows its colour at the end (at least ``held_share`` of what it showed in frame 0, in
    one of the last three frames) while a copy left its place (under ``held_share``) or its track
    ended more than ``moved_px`` from where it started, further than the object's, and not where
    the object's ended. None for a first frame without copies of the object's colour.

    Where the object left its place it is the object that moved, whatever a copy's track did: in
    a generated video a copy's track can take the carried object where the two cross in the
    image, and a copy's colour can fade, neither of which moves a copy. A video that moves the
    object and a copy both is not flagged."""
    if len(track.others) == 0:
        return None
    last = track.held[:, -3:].max(axis=1)
    if last[0] < held_share:
        return False
    end = _end(track.points, track.found)
    own = float(np.hypot(*(end - track.points[0])))
    for j, (points, found) in enumerate(zip(track.others, track.others_found, strict=True)):
        if last[j + 1] < held_share:
            return True
        copy_end = _end(points, found)
        moved = float(np.hypot(*(copy_end - points[0])))
        apart = float(np.hypot(*(copy_end - end)))
        if moved > moved_px and moved > own and apart > moved_px:
            return True
    return False


HIDDEN_SHARE = 0.5
"""A demonstration frame hides the object when it shows under this share of frame 0's object
pixels (behind the obstacle's wall, under the fingers)."""


def demo_hidden(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N,) the demonstration frames that hide the object (:data:`HIDDEN_SHARE`), from its (N, H, W)
    object masks; frame 0 never does."""
    counts = mask.reshape(len(mask), -1).sum(axis=1)
    return counts < HIDDEN_SHARE * max(int(counts[0]), 1)


def found_while_hidden(found: NDArray[np.bool_], mask: NDArray[np.bool_]) -> float | None:
    """The share of the demonstration's hiding frames in which the tracker saw the object in the
    video (None when the demonstration never hides it). Neither high nor low is better: a video
    that hides the object where the demonstration does scores low, one that draws it through the
    wall high; read it against ground truth's."""
    n = min(len(found), len(mask))
    hidden = demo_hidden(mask[:n])
    return float(found[:n][hidden].mean()) if hidden.any() else None


def found_after_hidden(found: NDArray[np.bool_], mask: NDArray[np.bool_]) -> float | None:
    """The share of the frames after the demonstration first hides the object, where it shows it
    again, in which the tracker saw the object in the video: whether the object comes back from
    behind the wall (None when the demonstration never hides it or never shows it again)."""
    n = min(len(found), len(mask))
    hidden = demo_hidden(mask[:n])
    if not hidden.any():
        return None
    after = np.zeros(n, bool)
    after[int(np.argmax(hidden)) :] = True
    back = after & ~hidden
    return float(found[:n][back].mean()) if back.any() else None

"""Every per-case figure of an evaluation, defined once: the registry the outputs read.

``results.json`` averages the figures marked ``averaged`` over a run's cases; ``results.md``
and ``report`` lay out their ``section`` tables; ``report --table`` takes the ones with a
``paper`` column; the run page (``index.html``) its ``page`` columns and ``case_column``
cells; ``benchmarks.yaml`` may bound any averaged one (``min_<key>`` / ``max_<key>``).

Adding a figure is one function that puts its key in a case's record (the metrics modules,
called from :mod:`d2a_bench.evaluation.case_eval`) and one :class:`Figure` here; docs/evaluation.md
shows it. Kept below the metrics and the outputs, so that none of them imports another for a name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from d2a_bench.errors import InvalidArgumentError

Needs = Literal["video", "depth", "weights", "lookalikes"]
Section = Literal["video", "trajectory", "replay", "depth"]


@dataclass(frozen=True, eq=False)
class FigureInputs:
    """What a figure's ``compute`` gets for one scored case."""

    case: Any
    """The :class:`~d2a_bench.conditioning.case.Case` (what the method was given)."""
    video: Any
    """The method's :class:`~d2a_bench.video.Video` as the judge read it (H.264 RGB, depth if any)."""
    episode: Any
    """The case's :class:`~d2a_bench.episode.Episode` (the demonstration, the simulator's truth)."""
    track: Any
    """The identity tracker's :class:`~d2a_bench.metrics.identity_tracker.IdentityTrack` of the video."""
    outcome: Any
    """The replay's :class:`~d2a_bench.replay.Outcome`."""


@dataclass(frozen=True)
class Figure:
    """One figure of a case record and of ``results.json``."""

    key: str
    """Its name in the case records and ``results.json``: what users parse and bounds name."""
    markdown: str
    """Its column heading in Markdown (``results.md``, ``report``, ``report --table``), without
    the arrow: :meth:`heading` adds it from ``better``."""
    latex: str
    """Its column heading in LaTeX (``report --table``'s ``table.tex``), without the arrow."""
    fmt: str
    """How its value is printed (a :func:`format` spec)."""
    better: Literal["higher", "lower"] | None
    """Which way is better (None: neither, a fraction of something)."""
    section: Section
    """Which of ``results.md``'s tables shows it."""
    description: str
    """What it is, in a sentence (docs/evaluation.md lists every one)."""
    unit: str = ""
    """Its unit (in the headings already; here for tools that read the registry)."""
    averaged: bool = True
    """``results.json`` reports its mean over the cases that have it (and bounds may name it)."""
    needs: Needs = "video"
    """Which cases have it: every scored video, a depth video, local DINOv2 / CLIP weights, or a
    first frame with copies of the object (the look-alikes); the others record None."""
    paper: Literal["paper", "d2a"] | None = None
    """A column of ``report --table``: one of the paper's Table 1, or one of d2a-bench's own."""
    page: bool = False
    """A column of the run page's summary table."""
    case_column: bool = False
    """A column of the run page's per-case table (sortable)."""
    compute: Callable[[FigureInputs], float | bool | None] | None = None
    """The function that gives its value for one scored case; None for the built-in figures,
    which :mod:`d2a_bench.evaluation.case_eval` computes in groups (one tracking serves many)."""

    def heading(self, latex: bool = False) -> str:
        """The heading with its arrow (``↑`` / ``↓``; LaTeX ``$\\uparrow$``)."""
        if latex:
            arrow = {"higher": r"$\uparrow$", "lower": r"$\downarrow$"}.get(self.better or "", "")
            return self.latex + arrow
        return self.markdown + {"higher": " ↑", "lower": " ↓"}.get(self.better or "", "")

    def cell(self, value: object) -> str:
        """The value as printed, ``n/a`` for None (a case's flag: ``yes`` / ``no``)."""
        if isinstance(value, bool):
            return "yes" if value else "no"
        return "n/a" if value is None else format(value, self.fmt)


def _hidden_figure(inputs: FigureInputs, after: bool) -> float | None:
    """``tracker_found_hidden`` / ``_after_hidden`` (imported here: the metrics sit above the registry)."""
    from d2a_bench.metrics.object_path import found_after_hidden, found_while_hidden

    compute = found_after_hidden if after else found_while_hidden
    return compute(inputs.track.found, inputs.episode.mask)


_VIDEO: Section = "video"
_TRAJ: Section = "trajectory"
_REPLAY: Section = "replay"
_DEPTH: Section = "depth"

FIGURES: tuple[Figure, ...] = (
    # The paper's Table 1 columns in its order, then ours.
    Figure(
        "motion_smoothness_linear",
        "Smoothness (linear)",
        r"Smooth.\ (lin.)",
        ".4f",
        "higher",
        _VIDEO,
        "VBench's motion smoothness with linear interpolation in place of AMT-S: comparable across "
        "rows here, not with VBench's published numbers.",
        paper="paper",
        page=True,
    ),
    Figure(
        "background_consistency_clip",
        "Bg. cons. (CLIP)",
        r"Bg.Cons.",
        ".4f",
        "higher",
        _VIDEO,
        "VBench's background consistency (CLIP); needs local weights (D2A_CLIP_WEIGHTS), never estimated.",
        needs="weights",
        paper="paper",
    ),
    Figure(
        "subject_consistency_dinov2",
        "Subj. cons. (DINOv2)",
        r"Subj.Cons.",
        ".4f",
        "higher",
        _VIDEO,
        "VBench's subject consistency (DINOv2); needs local weights (D2A_DINOV2_WEIGHTS), never estimated.",
        needs="weights",
        paper="paper",
    ),
    Figure(
        "flicker",
        "Temp. flicker",
        r"Tem.Fli.",
        ".4f",
        "higher",
        _VIDEO,
        "VBench's temporal flickering: (255 - mean |frame difference|) / 255.",
        paper="paper",
        page=True,
    ),
    Figure(
        "flicker_background",
        "Flicker (bg)",
        r"Fli.\ (bg)",
        ".4f",
        "higher",
        _VIDEO,
        "Temporal flickering on the simulator's background pixels only.",
    ),
    Figure(
        "traj_l1_px",
        "Object traj. L1 [px]",
        r"Obj.\ Traj.\ L1 [px]",
        ".2f",
        "lower",
        _TRAJ,
        "The paper's object trajectory error: mean |dx| + |dy| between the case's trajectory and the "
        "object's path that the identity tracker follows in the video, over the frames it sees it.",
        unit="px",
        paper="paper",
        page=True,
        case_column=True,
    ),
    Figure(
        "traj_l1_norm",
        "Traj. L1 / width",
        r"Traj.\ L1 / width",
        ".4f",
        "lower",
        _TRAJ,
        "traj_l1_px over the frame's width.",
    ),
    Figure(
        "tracker_found",
        "Tracked",
        r"Tracked",
        ".2f",
        "higher",
        _TRAJ,
        "The share of frames in which the identity tracker sees the object in the video (the "
        "trajectory figures average over those, or fill the gaps between them).",
        paper="d2a",
        page=True,
    ),
    Figure(
        "tracker_found_hidden",
        "Tracked while hidden",
        r"Tracked, hidden",
        ".2f",
        None,
        _TRAJ,
        "The share of the frames in which the demonstration hides the object (shows under half of "
        "its frame-0 pixels: behind the obstacle's wall, under the fingers) that the identity "
        "tracker sees it in the video; read against ground truth's (a video that draws the object "
        "through the wall scores higher); None when the demonstration never hides it.",
        compute=lambda inputs: _hidden_figure(inputs, after=False),
    ),
    Figure(
        "tracker_found_after_hidden",
        "Tracked after hiding",
        r"Tracked after hiding",
        ".2f",
        "higher",
        _TRAJ,
        "The share of the frames after the demonstration first hides the object, where it shows "
        "it again, that the identity tracker sees it in the video: whether the object comes back "
        "from behind the wall; None when the demonstration never hides it.",
        compute=lambda inputs: _hidden_figure(inputs, after=True),
    ),
    Figure(
        "traj_hsd_px",
        "HSD [px]",
        r"HSD [px]",
        ".2f",
        "lower",
        _TRAJ,
        "EWMBench's trajectory HSD as a distance: the symmetric Hausdorff distance between the "
        "tracked path and the case's, as point sets in the image.",
        unit="px",
        paper="d2a",
    ),
    Figure(
        "traj_ndtw_px",
        "nDTW [px]",
        r"nDTW [px]",
        ".2f",
        "lower",
        _TRAJ,
        "EWMBench's trajectory NDTW as a distance: dynamic time warping of the tracked path onto the "
        "case's, per aligned pair, in the image.",
        unit="px",
        paper="d2a",
    ),
    Figure(
        "wrong_object_moved_video",
        "Wrong object moved (video)",
        r"Wrong obj.\ (video)",
        ".2f",
        "lower",
        _TRAJ,
        "Whether the video moved a copy of the object (same colour, found in the first frame) "
        "instead of it: the object's place still holds it at the end while a copy's place is empty "
        "or its track moved away; a rate over the cases with copies.",
        needs="lookalikes",
        paper="d2a",
        page=True,
        case_column=True,
    ),
    Figure(
        "traj3d_l1_m",
        "Object traj. L1 3-D [m]",
        r"Traj.\ L1 3-D [m]",
        ".4f",
        "lower",
        _DEPTH,
        "The tracked path lifted with the video's own depth and the camera intrinsics against the "
        "case's 3-D trajectory: mean |dx| + |dy| + |dz| in the camera frame, over the found frames.",
        unit="m",
        needs="depth",
        paper="d2a",
        page=True,
        case_column=True,
    ),
    Figure(
        "traj_depth_err_m",
        "Object depth err. [m]",
        r"Obj.\ depth err.\ [m]",
        ".4f",
        "lower",
        _DEPTH,
        "The depth part alone: mean |z - z_ref| of the object in the video's depth, over the found frames.",
        unit="m",
        needs="depth",
        paper="d2a",
    ),
    Figure(
        "traj3d_hsd_m",
        "HSD 3-D [m]",
        r"HSD 3-D [m]",
        ".4f",
        "lower",
        _DEPTH,
        "The symmetric Hausdorff distance of the lifted path to the case's, in metres.",
        unit="m",
        needs="depth",
    ),
    Figure(
        "traj3d_ndtw_m",
        "nDTW 3-D [m]",
        r"nDTW 3-D [m]",
        ".4f",
        "lower",
        _DEPTH,
        "Dynamic time warping per aligned pair of the lifted path onto the case's, in metres.",
        unit="m",
        needs="depth",
    ),
    Figure(
        "traj3d_hsd_score",
        "HSD 3-D score",
        r"HSD 3-D score",
        ".3f",
        "higher",
        _DEPTH,
        "1 - HSD 3-D / the case path's extent (its farthest two points), clipped at 0: d2a-bench's "
        "normalisation by the reference path's size, in [0, 1].",
        needs="depth",
        paper="d2a",
    ),
    Figure(
        "traj3d_ndtw_score",
        "nDTW 3-D score",
        r"nDTW 3-D score",
        ".3f",
        "higher",
        _DEPTH,
        "1 - nDTW 3-D / the case path's extent, clipped at 0, in [0, 1].",
        needs="depth",
        paper="d2a",
    ),
    Figure(
        "replay_traj_l1_px",
        "Replay traj. L1 [px]",
        r"Replay Traj.\ L1 [px]",
        ".2f",
        "lower",
        _REPLAY,
        "The replayed object's projected centre (from the simulator) against the case's trajectory.",
        unit="px",
        paper="d2a",
        page=True,
    ),
    Figure(
        "replay_moved_other_object",
        "Moved another object (replay)",
        r"Moved other (replay)",
        ".2f",
        "lower",
        _REPLAY,
        "Whether the replay moved another object further than the env allows, whether or not an "
        "earlier failure names the case (a replay that grasps a copy is `never grasped`); a rate "
        "over the cases of envs with that limit.",
        needs="lookalikes",
        compute=lambda inputs: inputs.outcome.moved_other,
    ),
    Figure(
        "replay_traj_hsd_px",
        "Replay HSD [px]",
        r"Replay HSD [px]",
        ".2f",
        "lower",
        _REPLAY,
        "HSD of the replayed object's image path to the case's.",
        unit="px",
    ),
    Figure(
        "replay_traj_ndtw_px",
        "Replay nDTW [px]",
        r"Replay nDTW [px]",
        ".2f",
        "lower",
        _REPLAY,
        "nDTW of the replayed object's image path onto the case's.",
        unit="px",
    ),
    Figure(
        "replay_traj3d_l1_m",
        "Replay traj. L1 3-D [m]",
        r"Replay L1 3-D [m]",
        ".4f",
        "lower",
        _REPLAY,
        "The replayed object's centre against the demonstration's, mean |dx| + |dy| + |dz| in the "
        "camera frame (both from the simulator).",
        unit="m",
    ),
    Figure(
        "replay_traj3d_hsd_m",
        "Replay HSD 3-D [m]",
        r"Replay HSD 3-D [m]",
        ".4f",
        "lower",
        _REPLAY,
        "HSD of the replayed object's centre path to the demonstration's, in metres.",
        unit="m",
    ),
    Figure(
        "replay_traj3d_ndtw_m",
        "Replay nDTW 3-D [m]",
        r"Replay nDTW 3-D [m]",
        ".4f",
        "lower",
        _REPLAY,
        "nDTW of the replayed object's centre path onto the demonstration's, in metres.",
        unit="m",
    ),
    Figure(
        "replay_traj3d_hsd_score",
        "Replay HSD 3-D score",
        r"Replay HSD 3-D score",
        ".3f",
        "higher",
        _REPLAY,
        "1 - the replayed centre path's HSD to the demonstration's / that path's extent, in [0, 1].",
    ),
    Figure(
        "replay_traj3d_ndtw_score",
        "Replay nDTW 3-D score",
        r"Replay nDTW 3-D score",
        ".3f",
        "higher",
        _REPLAY,
        "1 - the replayed centre path's nDTW onto the demonstration's / that path's extent, in [0, 1].",
    ),
    Figure(
        "depth_ssim",
        "Depth SSIM",
        r"Depth SSIM",
        ".3f",
        "higher",
        _DEPTH,
        "SSIM of the video's relative depth against the demonstration's.",
        needs="depth",
        paper="d2a",
        page=True,
    ),
    Figure(
        "depth_psnr_db",
        "Depth PSNR [dB]",
        r"Depth PSNR",
        ".1f",
        "higher",
        _DEPTH,
        "PSNR of the video's relative depth against the demonstration's.",
        unit="dB",
        needs="depth",
        paper="d2a",
        page=True,
        case_column=True,
    ),
)
"""Every figure, in the order the tables show them."""

_REGISTERED: list[Figure] = []
ENTRY_POINTS = "d2a_bench.figures"
"""The entry-point group of installed packages' figures (each entry a :class:`Figure`), loaded in
every process on its first look at the registry: spawned evaluation workers included."""
_entry_points_loaded = False


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for entry in entry_points(group=ENTRY_POINTS):
        fig = entry.load()  # importing its module may register it already
        if not isinstance(fig, Figure):
            raise InvalidArgumentError(f"entry point {entry.name} ({entry.value}) is not a d2a-bench Figure")
        if fig.key not in {f.key for f in FIGURES + tuple(_REGISTERED)}:
            register_figure(fig)


def register_figure(fig: Figure) -> None:
    """Adds a figure (with its ``compute``) to every output: case records, ``results.json``'s
    means, the tables, the run page, and the names ``benchmarks.yaml`` may bound.

    Spawned evaluation workers see the figures of installed packages' :data:`ENTRY_POINTS` and
    of modules they import (a method plugin's); one registered only in the parent is computed
    only where the cases run in it (one worker).

    Raises:
        InvalidArgumentError: for a key a figure already has, or a figure without ``compute``.
    """
    if fig.key in {f.key for f in figures()} or fig.key in ("success", "success_rate"):
        raise InvalidArgumentError(f"a figure named {fig.key!r} exists already")
    if fig.compute is None:
        raise InvalidArgumentError(f"figure {fig.key!r}: a registered figure needs its compute function")
    _REGISTERED.append(fig)


def unregister_figure(key: str) -> None:
    """Removes a registered figure (the built-in ones stay)."""
    _REGISTERED[:] = [f for f in _REGISTERED if f.key != key]


def figures() -> tuple[Figure, ...]:
    """Every figure, the built-in ones in table order, then the registered ones (installed
    packages' :data:`ENTRY_POINTS` first)."""
    _load_entry_points()
    return FIGURES + tuple(_REGISTERED)


def mean_fields() -> tuple[str, ...]:
    """The keys ``results.json`` reports as their mean over the cases that have them."""
    return tuple(f.key for f in figures() if f.averaged)


SECTIONS: dict[Section, str] = {
    "video": "Video",
    "trajectory": "The object's path in the video (identity tracker)",
    "depth": "Depth, and the path in 3-D (methods that generate depth)",
    "replay": "The replayed object's path (simulator)",
}
"""``results.md``'s tables, in order, with their titles."""


def figure(key: str) -> Figure:
    """The registry's entry for ``key``.

    Raises:
        InvalidArgumentError: for a key no figure has.
    """
    for f in figures():
        if f.key == key:
            return f
    raise InvalidArgumentError(f"no figure is named {key!r}")


def in_section(section: Section) -> tuple[Figure, ...]:
    return tuple(f for f in figures() if f.section == section)


def paper_columns() -> tuple[Figure, ...]:
    """``report --table``'s columns: the paper's, then d2a-bench's, each in registry order."""
    every = figures()
    return tuple(f for f in every if f.paper == "paper") + tuple(f for f in every if f.paper == "d2a")


def computed(inputs: FigureInputs) -> dict[str, float | bool | None]:
    """The values of the figures that carry a ``compute`` function, for one scored case."""
    return {f.key: f.compute(inputs) for f in figures() if f.compute is not None}

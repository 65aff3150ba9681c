"""The built-in methods: the two bounds (``oracle``, ``first-frame``), the ``mismatched`` control and
``external``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from d2a_bench.cases.index import CaseSet
from d2a_bench.conditioning.case import Case
from d2a_bench.errors import D2AError, InvalidArgumentError
from d2a_bench.methods.base import MethodError, Video, VideoGenerator


class Oracle(VideoGenerator):
    """The ground-truth render of the expert's episode: an UPPER BOUND, not a method.

    It scores what the policy and replay lose on perfect video; no generator
    can be expected to beat it. ``degrade`` (``--method-option degrade=KIND``, one of
    :data:`~d2a_bench.methods.degrade.DEGRADATIONS`) makes that video imperfect the way
    generated video is (blurred, noisy, stalled, through the generator's autoencoder): what
    the judge loses on a near-perfect generator's output. With ``degrade=autoencoder``,
    ``generator`` (``--method-option generator=NAME|PATH``, default the shipped ``full``) names
    the generator checkpoint whose autoencoder the frames go through.
    """

    name = "oracle"
    label = "oracle (upper bound: ground-truth video)"
    outputs_depth = True
    needs_ground_truth = True

    def __init__(self, degrade: str = "none", generator: str = "") -> None:
        from d2a_bench.methods.degrade import DEGRADATIONS, degrader

        if generator and degrade != "autoencoder":
            raise MethodError("the oracle's generator option is for degrade=autoencoder")
        self.degrade = degrade
        self._degrade = degrader(degrade, generator or None)
        self._generator = ""
        if generator:
            from d2a_bench.generator.checkpoint import file_digest, resolve_generator

            self._generator = file_digest(resolve_generator(generator))
        if degrade != "none":
            self.label = f"oracle, {DEGRADATIONS[degrade]} (upper bound)"  # type: ignore[misc]

    def config(self) -> dict[str, Any]:
        if self.degrade == "none":
            return {}
        return {"degrade": self.degrade, **({"generator": self._generator} if self._generator else {})}

    def generate(self, case: Case, truth: Video | None = None) -> Video:
        if truth is None:
            raise MethodError("the oracle needs the expert's rendered episode")
        return self._degrade(truth)


class Mismatched(VideoGenerator):
    """A CONTROL: a real expert video, of another scene. It must fail.

    Each case gets the expert's rendered episode of a different scene of the same env (its seed
    drawn from a hash of the case's first frame, in ``[MISMATCH_SEED, MISMATCH_SEED + 10**6)``,
    beyond every suite's and dataset's seeds): plausible robot motion that does not fit the case.
    A judge that replays such videos to success would credit a generator for ignoring its inputs.
    """

    name = "mismatched"
    label = "mismatched (control: another scene's ground-truth video)"
    outputs_depth = True

    def __init__(self) -> None:
        self._envs: dict[str, Any] = {}

    def generate(self, case: Case, truth: Video | None = None) -> Video:
        import zlib

        from d2a_bench.experts import PickPlaceExpert
        from d2a_bench.registration import make_env
        from d2a_bench.rollout import record_episode

        if case.env_id not in self._envs:
            env = make_env(case.env_id)
            self._envs[case.env_id] = (env, PickPlaceExpert(env))
        env, expert = self._envs[case.env_id]
        seed = MISMATCH_SEED + zlib.crc32(case.first_rgb.tobytes()) % 10**6
        episode = record_episode(env, seed, expert)
        return Video(rgb=episode.rgb, depth_m=episode.depth_m.astype(np.float32))


MISMATCH_SEED = 50_000_000
"""Where the mismatched control's scenes start."""


class FirstFrame(VideoGenerator):
    """The first frame (and first depth frame) repeated: a LOWER BOUND (nothing moves)."""

    name = "first-frame"
    label = "first-frame (lower bound: static video)"
    outputs_depth = True

    def generate(self, case: Case, truth: Video | None = None) -> Video:
        n = case.n_frames
        return Video(
            rgb=np.repeat(case.first_rgb[None], n, axis=0),
            depth_m=np.repeat(case.first_depth_m[None].astype(np.float32), n, axis=0),
        )


def external_video_files(folder: Path) -> list[Path]:
    """The files of one case's video that :func:`read_external_video` reads (FORMAT.md's layout)."""
    files = [folder / "rgb.mp4", folder / "depth.npz"]
    files = [f for f in files if f.is_file()]
    if not (folder / "depth.npz").is_file() and (folder / "depth").is_dir():
        files += sorted((folder / "depth").glob("*.png"))
    return files


def read_external_video(folder: Path) -> Video:
    """A method's output for one case, laid out as ``export-cases`` documents (FORMAT.md)."""
    from d2a_bench.cases.io import read_png
    from d2a_bench.video import read_mp4

    rgb_path = folder / "rgb.mp4"
    if not rgb_path.is_file():
        raise MethodError(f"no video at {rgb_path}")
    try:
        rgb = read_mp4(rgb_path)
    except D2AError as exc:
        raise MethodError(str(exc)) from exc
    depth: np.ndarray | None = None
    npz = folder / "depth.npz"
    try:
        if npz.is_file():
            with np.load(npz) as data:
                if "depth_m" in data:
                    depth = data["depth_m"].astype(np.float32)
                elif "depth_mm" in data:
                    depth = data["depth_mm"].astype(np.float32) / 1000.0
                else:
                    raise MethodError(f"{npz} has neither a depth_m nor a depth_mm array")
        else:
            pngs = [f for f in external_video_files(folder) if f.suffix == ".png"]
            if pngs:
                depth = np.stack([read_png(f) for f in pngs]).astype(np.float32) / 1000.0
    except (OSError, ValueError) as exc:
        raise MethodError(f"cannot read the depth video in {folder} ({exc})") from exc
    if depth is not None:
        bad = int(np.count_nonzero(~np.isfinite(depth) | (depth < 0)))
        if bad:  # planar depth is a distance in metres: a negative or NaN value is a broken file
            raise MethodError(
                f"{folder}: {bad} depth pixels are negative or not finite; depth is planar metres "
                "(or millimetres in depth_mm), 65.535 m where nothing is seen (FORMAT.md)"
            )
    return Video(rgb=rgb, depth_m=depth)


def _has_depth(folder: Path) -> bool:
    return (folder / "depth.npz").is_file() or (folder / "depth").is_dir()


def _depth_of_all(videos: Path) -> str:
    """``yes`` when every case folder under ``videos`` holds a depth video, ``no`` when none does.

    Raises:
        InvalidArgumentError: when some do and some do not, naming a few of the odd ones out: one
            stray file must not decide how every other case is scored.
    """
    folders = sorted(d for d in videos.iterdir() if d.is_dir() and (d / "rgb.mp4").is_file())
    with_depth = [d.name for d in folders if _has_depth(d)]
    if not with_depth:
        return "no"
    if len(with_depth) == len(folders):
        return "yes"
    without = [d.name for d in folders if d.name not in with_depth]
    odd = with_depth if len(with_depth) <= len(without) else without
    raise InvalidArgumentError(
        f"--videos {videos}: {len(with_depth)} of {len(folders)} case folders hold a depth video and "
        f"{len(without)} do not (the odd ones out: {', '.join(odd[:3])}{', ...' if len(odd) > 3 else ''}); "
        "make them alike, or pass "
        "--method-option depth=no (score the RGB alone) or depth=yes (cases without depth error)"
    )


class External(VideoGenerator):
    """Videos someone else generated, read from ``videos/<case_id>/`` (see ``export-cases``' FORMAT.md).

    Whether it has depth is decided per run: ``outputs_depth`` is true when every case folder
    holds a depth video, false when none does, and a mix is refused (``depth=yes`` / ``no``
    decide it). Option ``label`` names the row. A
    ``cases.json`` in the videos folder (the one ``export-cases`` wrote, or a
    copy) ties the videos to their cases: the evaluator refuses other cases.
    """

    name = "external"
    cacheable = False

    def __init__(
        self,
        videos: str | Path | None = None,
        label: str | None = None,
        depth: str = "auto",
        resample: str | bool = False,
        aspect: str | None = None,
    ) -> None:
        from d2a_bench.cases.index import read_case_set
        from d2a_bench.methods.resampling import Resampling

        if videos is None:
            raise InvalidArgumentError("--method external needs --videos DIR (one folder per case id)")
        self.videos = Path(videos)
        if not self.videos.is_dir():
            raise InvalidArgumentError(f"--videos {self.videos} is not a folder")
        if depth not in ("auto", "yes", "no"):
            raise InvalidArgumentError("the external method's depth option is auto, yes or no")
        if depth == "auto":
            depth = _depth_of_all(self.videos)
        self.outputs_depth = depth == "yes"  # type: ignore[misc]
        self.label = label or f"external ({self.videos.name})"  # type: ignore[misc]
        self.cases = read_case_set(self.videos)
        on = resample if isinstance(resample, bool) else str(resample).lower() in ("1", "yes", "true", "on")
        if aspect is not None and not on:
            raise InvalidArgumentError("--resample-aspect applies only with --resample")
        self.resampling = Resampling(aspect) if on else None

    def config(self) -> dict[str, Any]:
        config: dict[str, Any] = {"videos": str(self.videos.resolve()), "depth": self.outputs_depth}
        if self.resampling:  # absent otherwise, so runs made before --resample existed still resume
            config["resample"] = self.resampling.describe()
        return config

    def inputs_digest(self, case_id: str) -> str:
        from d2a_bench.digests import files_digest

        folder = self.videos / case_id
        return files_digest(folder, external_video_files(folder))

    def bound_cases(self) -> CaseSet | None:
        return self.cases

    def generate(self, case: Case, truth: Video | None = None) -> Video:
        from d2a_bench.methods.resampling import ResampleError

        folder = self.videos / case.case_id
        video = read_external_video(folder)
        if self.outputs_depth and video.depth_m is None:
            raise MethodError(f"{folder} has no depth video (other cases do)")
        depth = video.depth_m if self.outputs_depth else None
        if self.resampling is None:
            return Video(video.rgb, depth)
        try:
            rgb, depth = self.resampling.apply(video.rgb, depth, case.n_frames, (case.width, case.height))
        except ResampleError as exc:
            raise MethodError(f"{folder}: {exc}") from exc
        return Video(rgb, depth)

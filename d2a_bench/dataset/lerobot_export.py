"""``export-dataset --format lerobot``: a d2a-bench dataset as a LeRobot v3.0 dataset.

LeRobot's v3.0 layout is files (its ``LeRobotDataset`` reads them; nothing here imports
LeRobot, which pins an older torch): ``meta/info.json`` (codebase version, fps, features,
path templates), ``meta/stats.json``, ``meta/tasks.parquet``,
``meta/episodes/chunk-XXX/file-XXX.parquet`` (one row per episode: its length, where its
frames and video lie, its statistics), ``data/chunk-XXX/file-XXX.parquet`` (one row per
frame, many episodes per file) and ``videos/<key>/chunk-XXX/file-XXX.mp4`` (many episodes
per file, each from its ``from_timestamp``).

What each frame holds (:func:`features` has the names and units):

- ``observation.images.rgb``: the dataset's own H.264 stream, remuxed (never re-encoded), so
  the frames are bit for bit those of ``rgb.mp4``.
- ``observation.images.depth``: depth as a 3-channel 8-bit PNG image, which LeRobot loads as a
  float32 (3, H, W) tensor in [0, 1], as it loads a camera: planar depth clipped to the env's
  ``near`` / ``far`` and scaled linearly (0 = near, 1 = far), the same value in all three
  channels, a pixel with no return reading as far. ``depth_m = near + value * (far - near)``,
  to (far - near) / 255 (4.5 mm for the shipped envs). Three channels because LeRobot's vision
  encoders (ACT's and Diffusion Policy's ResNets) take three, and 8 bits because its image
  loader keeps 16 bits only as int16, which its viewer and normalisers refuse; the exact
  millimetres stay in the source dataset (``benchmarks/results/lerobot_export.md``).
- ``object.mask``: the manipulated object's pixels, a 1-channel 8-bit PNG (loaded as 0.0 / 1.0).
  Not an ``observation.*`` key, so LeRobot's policies do not take it as a camera.
- ``observation.state``: the 7 arm joints [rad] and the finger opening [m], float64 as recorded.
- ``action``: the 7 joint targets [rad] and the gripper command (0 open, 1 closed), float32
  as recorded. The dataset has N frames and N-1 actions (action i takes frame i to i+1);
  LeRobot wants one per frame, so the last frame repeats the last action (hold) and carries
  ``next.done``.
- ``success``: the env's success at that frame, from replaying the recorded actions in the
  env (the replay's final success must equal the dataset's, else the export stops);
  ``object.pixel_xy`` and ``object.relative_depth``: the trajectory point q = (x, y, d) the
  benchmark conditions on; ``object.visible``.

The prompt is the task. Each episode's row in ``meta/episodes`` also carries its seed, env
id, the whole trajectory, the target, the camera's intrinsics and pose (``d2a/...`` columns);
``meta/info.json`` names the env, the camera, the depth encoding and the versions under
``d2a_bench``, and no path of the machine that wrote it.
"""

from __future__ import annotations

import re
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from d2a_bench.dataset.lerobot_features import (
    CHUNK_SIZE,
    CODEBASE_VERSION,
    DATA_FILE_MB,
    DEPTH_KEY,
    MASK_KEY,
    RGB_KEY,
    VIDEO_FILE_MB,
    DepthEncoding,
    data_schema,
    depth_frames,
    encode_mask_rle,
    features,
    png,
    require_pyarrow,
    state_and_action,
)
from d2a_bench.dataset.lerobot_files import DataFiles, VideoFiles, write_meta
from d2a_bench.dataset.lerobot_stats import feature_stats, sample_indices
from d2a_bench.dataset.reader import episode_folders, read_episode, read_manifest
from d2a_bench.episode import Episode
from d2a_bench.errors import DatasetError, InvalidArgumentError

EXPORT_DIRS = ("meta", "data", "videos")
"""What an export consists of: ``--overwrite`` replaces a folder holding these and nothing else."""
DEFAULT_ROOT = Path("~/.cache/huggingface/lerobot")
"""Where LeRobot looks for ``repo_id`` when ``$HF_LEROBOT_HOME`` is unset."""
REPO_NAME = re.compile(r"^(?!.*(\.\.|--))[A-Za-z0-9](?:[A-Za-z0-9._-]{0,94}[A-Za-z0-9])?$")
"""A Hugging Face repo name: letters, digits, ``-``, ``_``, ``.``; not starting or ending with
``-`` or ``.``; no ``--`` or ``..``; at most 96 characters."""


def check_repo_id(repo_id: str) -> str:
    """``repo_id`` if it is ``NAME`` or ``OWNER/NAME`` as the Hugging Face Hub spells them.

    Raises:
        InvalidArgumentError: naming what is wrong with it.
    """
    parts = repo_id.split("/") if repo_id else []
    if not 1 <= len(parts) <= 2 or not all(REPO_NAME.match(p) for p in parts):
        raise InvalidArgumentError(
            f"--repo-id {repo_id!r}: expected NAME or OWNER/NAME, each of letters, digits, '-', '_' and "
            "'.', not starting or ending with '-' or '.' (e.g. d2a/pickplace)"
        )
    return repo_id


# -- what a frame holds ------------------------------------------------------------
def replay(env: Any, seed: int, actions: NDArray[np.float32]) -> tuple[NDArray[np.bool_], NDArray[np.uint8]]:
    """Per-frame success and the rendered RGB of the recorded actions replayed in ``env``."""
    obs, info = env.reset(seed=seed)
    success, frames = [bool(info["success"])], [obs["rgb"]]
    for action in actions:
        obs, _, _, _, info = env.step(action)
        success.append(bool(info["success"]))
        frames.append(obs["rgb"])
    return np.array(success), np.stack(frames)


def default_root() -> Path:
    """``$HF_LEROBOT_HOME``, else LeRobot's default ``~/.cache/huggingface/lerobot``."""
    import os

    return Path(os.environ.get("HF_LEROBOT_HOME", DEFAULT_ROOT)).expanduser()


# -- the export ----------------------------------------------------------------------


@dataclass(frozen=True)
class LeRobotExport:
    repo_id: str
    path: Path
    episodes: int
    frames: int
    seconds: float
    size_bytes: int
    rgb_codec_psnr_db: float
    """PSNR of the exported RGB against the frames the replay rendered (the dataset's codec error)."""
    rgb_codec_max_abs: int


def load_line(done: LeRobotExport) -> str:
    """The Python line that loads the export with LeRobot, on machines without FFmpeg's shared
    libraries too (LeRobot's default video decoder, torchcodec, needs them; PyAV does not)."""
    return f"LeRobotDataset({done.repo_id!r}, root={str(done.path.resolve())!r}, video_backend='pyav')"


def check_destination(dest: Path, overwrite: bool) -> None:
    """Checks that the export may go to ``dest``: a new folder, or a previous export to replace.

    Raises:
        DatasetError: if a file stands where one of ``dest``'s folders should be, ``dest`` holds
            anything but an export (never deleted, with or without ``overwrite``), or holds an
            export and ``overwrite`` is not given.
    """
    blocking = next((p for p in dest.parents if p.exists() and not p.is_dir()), None)
    if blocking is not None:
        raise DatasetError(f"{blocking} is a file, so {dest} cannot be made; choose another --out")
    if not dest.exists():
        return
    foreign = [p.name for p in dest.iterdir()] if dest.is_dir() else [dest.name]
    foreign = [name for name in foreign if name not in EXPORT_DIRS]
    is_export = dest.is_dir() and (dest / "meta" / "info.json").is_file()
    if foreign or not is_export:
        shown = ", ".join(sorted(foreign)[:3]) or "no meta/info.json"
        raise DatasetError(
            f"{dest} exists and is not a LeRobot export ({shown}); it is left as it is: choose "
            "another --repo-id or --out"
        )
    if not overwrite:
        raise DatasetError(
            f"{dest} holds an export already; pass --overwrite to replace it, or another --repo-id"
        )


def install(staging: Path, dest: Path) -> None:
    """Puts the finished export in ``staging`` at ``dest``; a previous export there (checked by
    :func:`check_destination`: nothing but its own folders) goes only now, so a failed export
    loses nothing."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    staging.rename(dest)


def frame_rows(
    ep: Episode,
    success: NDArray[np.bool_],
    task: int,
    index: int,
    first: int,
    depth: DepthEncoding,
) -> tuple[list[dict[str, Any]], dict[str, dict[str, NDArray[Any]]], int]:
    """An episode's data rows, its statistics (on the values LeRobot will load) and their size [B]."""
    n = ep.n_frames
    fps = round(ep.fps)
    state, action = state_and_action(ep)
    columns = {
        "observation.state": state,
        "action": action,
        "success": success,
        "next.done": np.arange(n) == n - 1,
        "object.pixel_xy": ep.trajectory[:, :2],
        "object.relative_depth": ep.trajectory[:, 2],
        "object.visible": ep.trajectory_visible,
    }
    depth_u8 = depth_frames(ep.depth_m, depth)
    rows, size = [], 0
    for i in range(n):
        row = {k: (v[i].tolist() if np.ndim(v) > 1 else v[i].item()) for k, v in columns.items()}
        row[DEPTH_KEY] = {"bytes": png(depth_u8[i]), "path": None}
        row[MASK_KEY] = encode_mask_rle(ep.mask[i])
        row.update(
            timestamp=float(np.float32(i / fps)),
            frame_index=i,
            episode_index=index,
            index=first + i,
            task_index=task,
        )
        rows.append(row)
        size += len(row[DEPTH_KEY]["bytes"]) + len(row[MASK_KEY]) + 200
    stats = {k: feature_stats(np.asarray(v).reshape(n, -1)) for k, v in columns.items()}
    picked = sample_indices(n)
    stats[RGB_KEY] = feature_stats(ep.rgb[picked].transpose(0, 3, 1, 2), visual=True, scale=255.0)
    stats[DEPTH_KEY] = feature_stats(depth_u8[picked].transpose(0, 3, 1, 2), visual=True, scale=255.0)
    for key, values in (
        ("timestamp", np.arange(n) / fps),
        ("frame_index", np.arange(n)),
        ("episode_index", np.full(n, index)),
        ("index", first + np.arange(n)),
        ("task_index", np.full(n, task)),
    ):
        stats[key] = feature_stats(values.reshape(n, 1))
    return rows, stats, size


def episode_row(
    ep: Episode,
    folder: Path,
    index: int,
    first: int,
    data_file: tuple[int, int],
    video: tuple[tuple[int, int], float, float],
    stats: dict[str, dict[str, NDArray[Any]]],
) -> dict[str, Any]:
    """The episode's row of ``meta/episodes``: where its frames lie, its statistics, its d2a fields."""
    (video_chunk, video_file), from_ts, to_ts = video
    return {
        "episode_index": index,
        "tasks": [ep.prompt],
        "length": ep.n_frames,
        "data/chunk_index": data_file[0],
        "data/file_index": data_file[1],
        "dataset_from_index": first,
        "dataset_to_index": first + ep.n_frames,
        f"videos/{RGB_KEY}/chunk_index": video_chunk,
        f"videos/{RGB_KEY}/file_index": video_file,
        f"videos/{RGB_KEY}/from_timestamp": from_ts,
        f"videos/{RGB_KEY}/to_timestamp": to_ts,
        "meta/episodes/chunk_index": 0,
        "meta/episodes/file_index": 0,
        "d2a/seed": int(ep.seed),
        "d2a/env_id": ep.env_id,
        "d2a/trajectory": ep.trajectory.tolist(),
        "d2a/target_m": list(ep.target_m),
        "d2a/camera/intrinsics": ep.intrinsics.tolist(),
        "d2a/camera/T_world_cam": ep.T_world_cam.tolist(),
        "d2a/source_episode": folder.name,
        **{
            f"stats/{k}/{s}": np.asarray(v).reshape(-1).tolist() if s != "count" else [int(v[0])]
            for k, d in stats.items()
            for s, v in d.items()
        },
    }


def info_json(
    manifest: dict[str, Any],
    root: Path,
    rows: list[dict[str, Any]],
    frames: int,
    tasks: int,
    fps: int,
    feats: dict[str, dict[str, Any]],
    first: Episode,
) -> dict[str, Any]:
    """``meta/info.json``: LeRobot's fields, and under ``d2a_bench`` where the export came from
    (the dataset by name, seeds and versions: never a path of the machine that wrote it)."""
    from d2a_bench.versions import versions

    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "franka_panda",
        "total_episodes": len(rows),
        "total_frames": frames,
        "total_tasks": tasks,
        "chunks_size": CHUNK_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": VIDEO_FILE_MB,
        "fps": fps,
        "splits": {"train": f"0:{len(rows)}"},
        "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
        "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4",
        "features": feats,
        "d2a_bench": {
            "env_id": manifest["env_id"],
            "source_dataset": Path(root).resolve().name,
            "base_seed": manifest.get("base_seed"),
            "seeds": [r["d2a/seed"] for r in rows],
            "expert_success_rate": manifest.get("expert_success_rate"),
            "camera": {
                "intrinsics": first.intrinsics.tolist(),
                "T_world_cam": first.T_world_cam.tolist(),
                "convention": "OpenCV pinhole: x right, y down, z forward; pixels from the top-left "
                "corner; each episode's own in meta/episodes (d2a/camera/...)",
            },
            "versions": {**dict(manifest.get("versions", {})), "exporter": versions()},
            "action_of_the_last_frame": "repeats the last recorded action (hold); next.done marks it",
        },
    }


class _Written(NamedTuple):
    """What :func:`write_episodes` wrote: ``meta/episodes`` rows, tasks, statistics, frames."""

    episodes: list[dict[str, Any]]
    tasks: dict[str, int]
    stats: list[dict[str, Any]]
    frames: int
    codec: _CodecError


def write_episodes(
    env: Any,
    folders: list[Path],
    first: Episode,
    staging: Path,
    feats: dict[str, dict[str, Any]],
    depth: DepthEncoding,
    progress: bool,
) -> _Written:
    """Every episode's frames and video into ``staging``, each replayed in ``env`` first.

    Raises:
        DatasetError: if replaying an episode's actions does not reproduce its success.
    """
    data, videos = DataFiles(staging, data_schema(require_pyarrow(), feats)), VideoFiles(staging)
    written = _Written([], {}, [], 0, _CodecError())
    frames = 0
    try:
        for index, folder in enumerate(tqdm(folders, desc="lerobot", disable=not progress, unit="ep")):
            ep = first if index == 0 else read_episode(folder)
            success, rendered = replay(env, ep.seed, ep.actions)
            if bool(success[-1]) != ep.success:
                raise DatasetError(
                    f"{folder}: replaying its actions gives success={bool(success[-1])}, the dataset "
                    f"says {ep.success}: this simulator does not reproduce the dataset (MuJoCo version?)"
                )
            written.codec.add(ep.rgb, rendered)
            task = written.tasks.setdefault(ep.prompt, len(written.tasks))
            rows, stats, size = frame_rows(ep, success, task, index, frames, depth)
            where = data.add(rows, size)
            video = videos.add(folder / "rgb.mp4", ep.n_frames, ep.fps)
            written.episodes.append(episode_row(ep, folder, index, frames, where, video, stats))
            written.stats.append(stats)
            frames += ep.n_frames
        data.flush()
    finally:
        videos.close()
    return written._replace(frames=frames)


def export_lerobot(
    root: Path,
    repo_id: str,
    out: Path | None = None,
    *,
    progress: bool = True,
    overwrite: bool = False,
) -> LeRobotExport:
    """Writes the successful episodes of the dataset ``root`` as the LeRobot dataset ``repo_id``
    in ``out/repo_id`` (``out`` default: :func:`default_root`).

    Raises:
        InvalidArgumentError: for a ``repo_id`` that is not ``name`` or ``owner/name``.
        DatasetError: if the destination holds anything but an export, holds an export and
            ``overwrite`` is not given, the dataset holds no successful episode, or replaying an
            episode's actions does not reproduce its success.
    """
    require_pyarrow()
    dest = (Path(out) if out is not None else default_root()) / check_repo_id(repo_id)
    manifest = read_manifest(Path(root))
    folders = episode_folders(Path(root))
    if not folders:
        raise DatasetError(f"{root} holds no successful episodes to export")
    check_destination(dest, overwrite)
    staging = dest.with_name(f".{dest.name}.exporting")
    shutil.rmtree(staging, ignore_errors=True)  # what a killed export left
    import gymnasium

    import d2a_bench  # noqa: F401  (registers the env ids)

    first = read_episode(folders[0])
    fps = round(first.fps)
    if abs(first.fps - fps) > 1e-9:
        raise DatasetError(f"{folders[0]}: LeRobot wants an integer fps, the dataset has {first.fps}")
    depth = DepthEncoding(first.depth_near_m, first.depth_far_m)
    feats = features(first.rgb.shape[1], first.rgb.shape[2], fps, depth)
    env = gymnasium.make(manifest["env_id"])
    start = time.monotonic()
    try:
        written = write_episodes(env, folders, first, staging, feats, depth, progress)
        info = info_json(
            manifest, Path(root), written.episodes, written.frames, len(written.tasks), fps, feats, first
        )
        write_meta(staging, written.episodes, written.tasks, written.stats, info)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        env.close()
    install(staging, dest)
    size = sum(f.stat().st_size for f in dest.rglob("*") if f.is_file())
    seconds, codec = time.monotonic() - start, written.codec
    return LeRobotExport(
        repo_id, dest, len(written.episodes), written.frames, seconds, size, codec.psnr_db(), codec.max_abs
    )


class _CodecError:
    """The exported RGB against the replay's rendered frames, summed over episodes."""

    def __init__(self) -> None:
        self.sq_err, self.n_px, self.max_abs = 0.0, 0, 0

    def add(self, rgb: NDArray[np.uint8], rendered: NDArray[np.uint8]) -> None:
        err = rgb.astype(np.int16) - rendered.astype(np.int16)
        self.sq_err += float(np.sum(err.astype(np.float64) ** 2))
        self.n_px += err.size
        self.max_abs = max(self.max_abs, int(np.abs(err).max()))

    def psnr_db(self) -> float:
        return (
            float("inf") if self.sq_err == 0 else float(10 * np.log10(255.0**2 / (self.sq_err / self.n_px)))
        )

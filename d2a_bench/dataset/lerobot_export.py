"""``export-dataset --format lerobot``: a d2a-bench dataset as a LeRobot v3.0 dataset.

LeRobot's v3.0 layout is files (its ``LeRobotDataset`` reads them; nothing here imports
LeRobot, which pins an older torch): ``meta/info.json`` (codebase version, fps, features,
path templates), ``meta/stats.json``, ``meta/tasks.parquet``,
``meta/episodes/chunk-XXX/file-XXX.parquet`` (one row per episode: its length, where its
frames and video lie, its statistics), ``data/chunk-XXX/file-XXX.parquet`` (one row per
frame, many episodes per file) and ``videos/<key>/chunk-XXX/file-XXX.mp4`` (many episodes
per file, each from its ``from_timestamp``).

What each frame holds (``FEATURES`` has the names and units):

- ``observation.images.rgb``: the dataset's own H.264 stream, remuxed (the packets copied
  with their timestamps shifted, never re-encoded), so the frames are bit for bit those of
  ``rgb.mp4``; their error against the rendered frames is the dataset's codec error.
- ``observation.depth_mm``: depth as a 16-bit greyscale PNG per frame, millimetres, exactly
  the dataset's ``depth_mm.npz`` (65535: no return). LeRobot 0.4.4 has no depth video type,
  and its video decoders return 8-bit RGB; an ``image`` feature keeps all 16 bits and loads
  through LeRobot as an integer tensor of millimetres (see the README for the sizes).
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
id, the whole trajectory, the target and the object (``d2a/...`` columns), and
``meta/info.json`` names the env and the versions under ``d2a_bench``.

Statistics are LeRobot's (min, max, mean, std, count, q01/q10/q50/q90/q99 per episode over
frames, visual features per channel over LeRobot's sample of frames and scaled to [0, 1];
the dataset's the count-weighted pooling of the episodes'), with two departures, both on
purpose: quantiles are exact (``numpy.quantile``) where LeRobot estimates them from
histograms, and depth's are in millimetres, the unit its loader returns, where LeRobot's
image code would read 8 bits and divide by 255.
"""

from __future__ import annotations

import io
import json
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from d2a_bench.dataset.reader import episode_folders, read_episode, read_manifest
from d2a_bench.episode import Episode
from d2a_bench.errors import DatasetError, InvalidArgumentError, MissingExtraError

CODEBASE_VERSION = "v3.0"
CHUNK_SIZE = 1000
"""Files per chunk folder (LeRobot's default)."""
DATA_FILE_MB = 100
VIDEO_FILE_MB = 200
"""A new data / video file starts once the current one would pass this size (LeRobot's defaults)."""
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
RGB_KEY = "observation.images.rgb"
DEPTH_KEY = "observation.depth_mm"
JOINT_NAMES = tuple(f"joint{i}" for i in range(1, 8))
DEFAULT_ROOT = Path("~/.cache/huggingface/lerobot")
"""Where LeRobot looks for ``repo_id`` when ``$HF_LEROBOT_HOME`` is unset."""


def _pyarrow() -> Any:
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError as exc:
        raise MissingExtraError(
            "export-dataset --format lerobot needs pyarrow: pip install 'd2a-bench[lerobot]'"
        ) from exc
    return pyarrow


def features(height: int, width: int, fps: int) -> dict[str, dict[str, Any]]:
    """The LeRobot features of an export (``meta/info.json``), LeRobot's own five first."""
    scalar = {"shape": [1], "names": None}
    return {
        RGB_KEY: {
            "dtype": "video",
            "shape": [height, width, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": height,
                "video.width": width,
                "video.codec": "h264",
                "video.pix_fmt": "yuv420p",
                "video.is_depth_map": False,
                "video.fps": fps,
                "video.channels": 3,
                "has_audio": False,
            },
        },
        DEPTH_KEY: {
            "dtype": "image",
            "shape": [height, width, 1],
            "names": ["height", "width", "channels"],
            "info": {"unit": "mm", "encoding": "16-bit greyscale PNG", "no_return": 65535},
        },
        "observation.state": {
            "dtype": "float64",
            "shape": [8],
            "names": [*(f"{j}.pos_rad" for j in JOINT_NAMES), "gripper.opening_m"],
        },
        "action": {
            "dtype": "float32",
            "shape": [8],
            "names": [*(f"{j}.target_rad" for j in JOINT_NAMES), "gripper.command"],
        },
        "success": {"dtype": "bool", **scalar},
        "next.done": {"dtype": "bool", **scalar},
        "object.pixel_xy": {"dtype": "float64", "shape": [2], "names": ["x_px", "y_px"]},
        "object.relative_depth": {"dtype": "float64", **scalar},
        "object.visible": {"dtype": "bool", **scalar},
        "timestamp": {"dtype": "float32", **scalar},
        "frame_index": {"dtype": "int64", **scalar},
        "episode_index": {"dtype": "int64", **scalar},
        "index": {"dtype": "int64", **scalar},
        "task_index": {"dtype": "int64", **scalar},
    }


# -- statistics ----------------------------------------------------------------


def sample_indices(n: int) -> list[int]:
    """The frames LeRobot samples from an episode of ``n`` for visual statistics: 100 evenly
    spaced (all of them below 100), growing as n**0.75 up to 10000."""
    count = max(min(100, n), min(int(n**0.75), 10_000))
    return np.round(np.linspace(0, n - 1, count)).astype(int).tolist()


def feature_stats(values: NDArray[Any], visual: bool = False, scale: float = 1.0) -> dict[str, NDArray[Any]]:
    """One episode's statistics of one feature: per component over frames, or for a visual
    feature (N, C, H, W) per channel with shape (C, 1, 1), divided by ``scale``."""
    x = np.asarray(values, dtype=np.float64)
    if visual:
        n, c = x.shape[:2]
        flat = x.transpose(0, 2, 3, 1).reshape(-1, c)
    else:
        n = x.shape[0]
        flat = x.reshape(n, -1)
    stats = {
        "min": flat.min(axis=0),
        "max": flat.max(axis=0),
        "mean": flat.mean(axis=0),
        "std": flat.std(axis=0),
    }
    for q, value in zip(QUANTILES, np.quantile(flat, QUANTILES, axis=0), strict=True):  # one sort
        stats[f"q{round(q * 100):02d}"] = value
    shape = (-1, 1, 1) if visual else x.shape[1:] or (1,)
    out = {k: (v / scale).reshape(shape) for k, v in stats.items()}
    out["count"] = np.array([n])
    return out


def pool_stats(episodes: list[dict[str, NDArray[Any]]]) -> dict[str, NDArray[Any]]:
    """The dataset's statistics of a feature from its episodes' (LeRobot's pooling: extremes of
    the extremes, count-weighted means and quantiles, the parallel variance)."""
    counts = np.array([float(e["count"][0]) for e in episodes])
    total = counts.sum()
    w = counts.reshape(-1, *([1] * episodes[0]["mean"].ndim))
    means = np.stack([e["mean"] for e in episodes])
    mean = (means * w).sum(axis=0) / total
    var = ((np.stack([e["std"] for e in episodes]) ** 2 + (means - mean) ** 2) * w).sum(axis=0) / total
    out = {
        "min": np.min(np.stack([e["min"] for e in episodes]), axis=0),
        "max": np.max(np.stack([e["max"] for e in episodes]), axis=0),
        "mean": mean,
        "std": np.sqrt(var),
        "count": np.array([int(total)]),
    }
    for q in (k for k in episodes[0] if k.startswith("q")):
        out[q] = (np.stack([e[q] for e in episodes]) * w).sum(axis=0) / total
    return out


def _jsonable(stats: dict[str, dict[str, NDArray[Any]]]) -> dict[str, dict[str, Any]]:
    return {k: {s: np.asarray(v).tolist() for s, v in d.items()} for k, d in stats.items()}


# -- video ---------------------------------------------------------------------


class _VideoFile:
    """One ``videos/<key>/chunk-XXX/file-XXX.mp4``: episodes' H.264 packets appended, their
    timestamps shifted so each episode starts where the previous ended."""

    def __init__(self, path: Path, template: Any) -> None:
        import av

        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.container = av.open(str(path), "w", format="mp4")
        self.stream = self.container.add_stream_from_template(template)
        self.time_base = template.time_base
        self.extradata = bytes(template.codec_context.extradata or b"")
        self.next_ticks = 0
        self.bytes = 0

    def append(self, mp4: Path, n_frames: int, fps: float) -> tuple[float, float]:
        """Copies ``mp4``'s packets in; (from_timestamp, to_timestamp) of the episode [s]."""
        import av

        start = self.next_ticks
        with av.open(str(mp4)) as source:
            stream = source.streams.video[0]
            if stream.time_base != self.time_base or bytes(stream.codec_context.extradata or b"") != (
                self.extradata
            ):
                raise DatasetError(
                    f"{mp4}: its H.264 stream is encoded unlike the first episode's (time base "
                    f"{stream.time_base} vs {self.time_base}, or other codec settings); an export "
                    "copies the packets of one encoding: regenerate the dataset with one d2a-bench"
                )
            for packet in source.demux(stream):
                if packet.dts is None or packet.pts is None:  # the demuxer's empty flush packet
                    continue
                packet.pts = packet.pts + start
                packet.dts = packet.dts + start
                packet.stream = self.stream
                self.container.mux(packet)
                self.bytes += packet.size
        assert self.time_base is not None
        ticks = round(n_frames / fps / self.time_base)
        self.next_ticks = start + ticks
        return float(start * self.time_base), float(self.next_ticks * self.time_base)

    def close(self) -> None:
        self.container.close()


# -- the export ------------------------------------------------------------------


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


def state_and_action(ep: Episode) -> tuple[NDArray[np.float64], NDArray[np.float32]]:
    """Every frame's ``observation.state`` (7 joints, finger opening) and ``action`` (the last
    frame repeats the last of the N-1 recorded actions)."""
    state = np.concatenate([ep.joints, ep.gripper_opening_m[:, None]], axis=1)
    return state, np.concatenate([ep.actions, ep.actions[-1:]], axis=0).astype(np.float32)


def _png16(frame: NDArray[np.uint16]) -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(frame, dtype=np.uint16)).save(buffer, format="PNG", compress_level=6)
    return buffer.getvalue()


def _replay(env: Any, seed: int, actions: NDArray[np.float32]) -> tuple[NDArray[np.bool_], NDArray[np.uint8]]:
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
        DatasetError: if the folder exists (without ``overwrite``), the dataset holds no
            successful episode, or replaying an episode's actions does not reproduce its success.
    """
    pa = _pyarrow()
    import pyarrow.parquet as pq

    if not repo_id or repo_id.count("/") > 1 or repo_id.startswith("/") or ".." in repo_id:
        raise InvalidArgumentError(f"--repo-id {repo_id!r}: expected NAME or OWNER/NAME")
    dest = (Path(out) if out is not None else default_root()) / repo_id
    if dest.exists():
        if not overwrite:
            raise DatasetError(f"{dest} exists already; pass --overwrite or another --repo-id")
        shutil.rmtree(dest)
    manifest = read_manifest(Path(root))
    folders = episode_folders(Path(root))
    if not folders:
        raise DatasetError(f"{root} holds no successful episodes to export")

    import gymnasium

    import d2a_bench  # noqa: F401  (registers the env ids)
    from d2a_bench.versions import versions

    env_id = manifest["env_id"]
    env = gymnasium.make(env_id)
    start_time = time.monotonic()
    tasks: dict[str, int] = {}
    episode_rows: list[dict[str, Any]] = []
    all_stats: list[dict[str, dict[str, NDArray[Any]]]] = []
    data_rows: list[dict[str, Any]] = []
    data_file = (0, 0)
    data_bytes = 0
    video: _VideoFile | None = None
    video_file = (0, 0)
    frame_total = 0
    sq_err, n_px, max_abs = 0.0, 0, 0
    fps_int = 0
    feats: dict[str, dict[str, Any]] = {}

    def flush_data() -> None:
        nonlocal data_rows, data_bytes
        if data_rows:
            table = pa.Table.from_pylist(data_rows, schema=_data_schema(pa, feats))
            path = dest / _file_path("data", data_file, "parquet")
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(table, path)
        data_rows, data_bytes = [], 0

    try:
        for index, folder in enumerate(tqdm(folders, desc="lerobot", disable=not progress, unit="ep")):
            ep = read_episode(folder)
            depth_mm = _depth_mm(folder)
            n = ep.rgb.shape[0]
            if not fps_int:
                fps_int = round(ep.fps)
                if abs(ep.fps - fps_int) > 1e-9:
                    raise DatasetError(f"{folder}: LeRobot wants an integer fps, the dataset has {ep.fps}")
                feats = features(ep.rgb.shape[1], ep.rgb.shape[2], fps_int)
            success, rendered = _replay(env, ep.seed, ep.actions)
            if bool(success[-1]) != ep.success:
                raise DatasetError(
                    f"{folder}: replaying its actions gives success={bool(success[-1])}, the dataset "
                    f"says {ep.success}: this simulator does not reproduce the dataset (MuJoCo version?)"
                )
            err = ep.rgb.astype(np.int16) - rendered.astype(np.int16)
            sq_err += float(np.sum(err.astype(np.float64) ** 2))
            n_px += err.size
            max_abs = max(max_abs, int(np.abs(err).max()))
            task = tasks.setdefault(ep.prompt, len(tasks))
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
            for i in range(n):
                data_rows.append(
                    {
                        **{k: (v[i].tolist() if np.ndim(v) > 1 else v[i].item()) for k, v in columns.items()},
                        DEPTH_KEY: {"bytes": _png16(depth_mm[i]), "path": None},
                        "timestamp": float(np.float32(i / fps_int)),
                        "frame_index": i,
                        "episode_index": index,
                        "index": frame_total + i,
                        "task_index": task,
                    }
                )
                data_bytes += len(data_rows[-1][DEPTH_KEY]["bytes"]) + 200
            stats = {k: feature_stats(np.asarray(v).reshape(n, -1)) for k, v in columns.items()}
            picked = sample_indices(n)
            stats[RGB_KEY] = feature_stats(ep.rgb[picked].transpose(0, 3, 1, 2), visual=True, scale=255.0)
            stats[DEPTH_KEY] = feature_stats(depth_mm[picked][:, None], visual=True)
            for key, values in (
                ("timestamp", np.arange(n) / fps_int),
                ("frame_index", np.arange(n)),
                ("episode_index", np.full(n, index)),
                ("index", frame_total + np.arange(n)),
                ("task_index", np.full(n, task)),
            ):
                stats[key] = feature_stats(values.reshape(n, 1))
            all_stats.append(stats)

            if video is None or video.bytes > VIDEO_FILE_MB * 1e6:
                if video is not None:
                    video.close()
                    video_file = _next_file(video_file)
                import av

                with av.open(str(folder / "rgb.mp4")) as first:
                    video = _VideoFile(
                        dest / _file_path(f"videos/{RGB_KEY}", video_file, "mp4"), first.streams.video[0]
                    )
            from_ts, to_ts = video.append(folder / "rgb.mp4", n, ep.fps)
            episode_rows.append(
                {
                    "episode_index": index,
                    "tasks": [ep.prompt],
                    "length": n,
                    "data/chunk_index": data_file[0],
                    "data/file_index": data_file[1],
                    "dataset_from_index": frame_total,
                    "dataset_to_index": frame_total + n,
                    f"videos/{RGB_KEY}/chunk_index": video_file[0],
                    f"videos/{RGB_KEY}/file_index": video_file[1],
                    f"videos/{RGB_KEY}/from_timestamp": from_ts,
                    f"videos/{RGB_KEY}/to_timestamp": to_ts,
                    "meta/episodes/chunk_index": 0,
                    "meta/episodes/file_index": 0,
                    "d2a/seed": int(ep.seed),
                    "d2a/env_id": ep.env_id,
                    "d2a/trajectory": ep.trajectory.tolist(),
                    "d2a/target_m": list(ep.target_m),
                    "d2a/source_episode": folder.name,
                    **{
                        f"stats/{k}/{s}": np.asarray(v).reshape(-1).tolist() if s != "count" else [int(v[0])]
                        for k, d in stats.items()
                        for s, v in d.items()
                    },
                }
            )
            frame_total += n
            if data_bytes > DATA_FILE_MB * 1e6:
                flush_data()
                data_file = _next_file(data_file)
        flush_data()
    finally:
        env.close()
        if video is not None:
            video.close()

    meta = dest / "meta"
    (meta / "episodes/chunk-000").mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(episode_rows), meta / "episodes/chunk-000/file-000.parquet")
    _write_tasks(pa, pq, tasks, meta / "tasks.parquet")
    pooled = {k: pool_stats([s[k] for s in all_stats]) for k in all_stats[0]}
    (meta / "stats.json").write_text(json.dumps(_jsonable(pooled), indent=1))
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "franka_panda",
        "total_episodes": len(episode_rows),
        "total_frames": frame_total,
        "total_tasks": len(tasks),
        "chunks_size": CHUNK_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": VIDEO_FILE_MB,
        "fps": fps_int,
        "splits": {"train": f"0:{len(episode_rows)}"},
        "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
        "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4",
        "features": feats,
        "d2a_bench": {
            "env_id": env_id,
            "source": str(Path(root).resolve()),
            "seeds": [r["d2a/seed"] for r in episode_rows],
            "expert_success_rate": manifest.get("expert_success_rate"),
            "versions": {**dict(manifest.get("versions", {})), "exporter": versions()},
            "action_of_the_last_frame": "repeats the last recorded action (hold); next.done marks it",
        },
    }
    (meta / "info.json").write_text(json.dumps(info, indent=4))
    size = sum(f.stat().st_size for f in dest.rglob("*") if f.is_file())
    psnr = float("inf") if sq_err == 0 else 10 * np.log10(255.0**2 / (sq_err / n_px))
    return LeRobotExport(
        repo_id, dest, len(episode_rows), frame_total, time.monotonic() - start_time, size, psnr, max_abs
    )


def _depth_mm(folder: Path) -> NDArray[np.uint16]:
    """The episode's depth exactly as stored (uint16 millimetres)."""
    with np.load(folder / "depth_mm.npz") as data:
        return np.asarray(data["depth_mm"], dtype=np.uint16)


def _file_path(kind: str, where: tuple[int, int], ext: str) -> str:
    return f"{kind}/chunk-{where[0]:03d}/file-{where[1]:03d}.{ext}"


def _next_file(where: tuple[int, int]) -> tuple[int, int]:
    chunk, file = where
    return (chunk + 1, 0) if file == CHUNK_SIZE - 1 else (chunk, file + 1)


_ARROW_SCALARS = {"bool": "bool_", "float32": "float32", "float64": "float64", "int64": "int64"}


def _data_schema(pa: Any, feats: dict[str, dict[str, Any]]) -> Any:
    """The data files' columns, typed as LeRobot's loader casts them (``datasets`` features:
    a scalar for shape (1,), a fixed-size list for a vector, a {bytes, path} struct for an image)."""
    fields = []
    for key, ft in feats.items():
        if ft["dtype"] == "video":
            continue
        if ft["dtype"] == "image":
            fields.append(pa.field(key, pa.struct([("bytes", pa.binary()), ("path", pa.string())])))
            continue
        scalar = getattr(pa, _ARROW_SCALARS[ft["dtype"]])()
        fields.append(pa.field(key, scalar if ft["shape"] == [1] else pa.list_(scalar, ft["shape"][0])))
    return pa.schema(fields)


def _write_tasks(pa: Any, pq: Any, tasks: dict[str, int], path: Path) -> None:
    """``meta/tasks.parquet`` as pandas writes LeRobot's task table: the task strings as the
    index, ``task_index`` the one column (the pandas metadata lets pandas restore the index)."""
    names = list(tasks)
    pandas_meta = {
        "index_columns": ["__index_level_0__"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": None,
                "field_name": "__index_level_0__",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "d2a-bench", "version": "1"},
        "pandas_version": "2.2.0",
    }
    table = pa.table(
        {
            "task_index": pa.array([tasks[t] for t in names], pa.int64()),
            "__index_level_0__": pa.array(names, pa.string()),
        }
    ).replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})
    pq.write_table(table, path)


# -- the check -------------------------------------------------------------------


@dataclass(frozen=True)
class LeRobotCheck:
    """What :func:`check_lerobot_export` found: every figure against the source dataset."""

    episodes: int
    frames: int
    state_action_mismatches: int
    """Frames whose state or action differs from the recorded one in any bit."""
    depth_mismatched_pixels: int
    rgb_max_abs_vs_dataset: int
    """Largest pixel difference between the export's decoded video and the dataset's (0: the same stream)."""
    replay_mismatches: list[str]
    """Episodes whose success, replaying the export's actions, differs from the recorded one."""

    @property
    def ok(self) -> bool:
        return not (
            self.state_action_mismatches
            or self.depth_mismatched_pixels
            or self.rgb_max_abs_vs_dataset
            or self.replay_mismatches
        )


class ExportReader:
    """Reads an export back with pyarrow and PyAV (not LeRobot), an episode at a time.

    It keeps the data file and the video decoder it last used, so reading the episodes in
    order reads every file once and decodes every video once."""

    def __init__(self, path: Path) -> None:
        _pyarrow()
        import pyarrow.parquet as pq

        self.path = Path(path)
        self.info = json.loads((self.path / "meta/info.json").read_text())
        self.episodes = {
            e["episode_index"]: e for e in pq.read_table(self.path / "meta/episodes").to_pylist()
        }
        self._table: tuple[Path, dict[str, Any], NDArray[np.int64]] | None = None
        self._video: dict[str, Any] | None = None

    def _rows(self, ep: dict[str, Any]) -> dict[str, Any]:
        import pyarrow.parquet as pq

        path = self.path / self.info["data_path"].format(
            chunk_index=ep["data/chunk_index"], file_index=ep["data/file_index"]
        )
        if self._table is None or self._table[0] != path:
            data = pq.read_table(path).to_pydict()
            self._table = (path, data, np.asarray(data["episode_index"]))
        _, data, episode_of = self._table
        rows = np.flatnonzero(episode_of == ep["episode_index"])
        return {k: [v[i] for i in rows] for k, v in data.items()}

    def _frames(self, path: Path, start: float, stop: float) -> NDArray[np.uint8]:
        """The frames of ``path`` shown from ``start`` to ``stop`` [s]: decoding on from where the
        last call stopped, or from a seek when asked for an earlier span or another file."""
        import av

        half = 0.5 / self.info["fps"]
        v = self._video
        if v is None or v["path"] != path or v["time"] > start + half:
            if v is not None:
                v["container"].close()
            container = av.open(str(path))
            stream = container.streams.video[0]
            assert stream.time_base is not None
            container.seek(int(start / stream.time_base), stream=stream, backward=True)
            v = self._video = {"path": path, "container": container, "frames": container.decode(stream)}
            v["time"], v["pending"] = 0.0, None
        frames = []
        while True:
            frame = v["pending"] or next(v["frames"], None)
            v["pending"] = None
            if frame is None:
                break
            t = float(frame.time)
            v["time"] = t
            if t < start - half:
                continue
            if t >= stop - half:
                v["pending"] = frame
                break
            frames.append(frame.to_ndarray(format="rgb24"))
        return np.stack(frames)

    def episode(self, index: int) -> dict[str, Any]:
        """Episode ``index``'s frames as arrays (depth decoded from its PNGs, RGB from its video
        span) and, under ``meta``, its row of ``meta/episodes``."""
        from PIL import Image

        ep = self.episodes[index]
        data = self._rows(ep)
        out: dict[str, Any] = {k: np.asarray(v) for k, v in data.items() if k != DEPTH_KEY}
        out[DEPTH_KEY] = np.stack([np.asarray(Image.open(io.BytesIO(d["bytes"]))) for d in data[DEPTH_KEY]])
        video = self.path / self.info["video_path"].format(
            video_key=RGB_KEY,
            chunk_index=ep[f"videos/{RGB_KEY}/chunk_index"],
            file_index=ep[f"videos/{RGB_KEY}/file_index"],
        )
        out[RGB_KEY] = self._frames(
            video, ep[f"videos/{RGB_KEY}/from_timestamp"], ep[f"videos/{RGB_KEY}/to_timestamp"]
        )
        out["meta"] = ep
        return out

    def close(self) -> None:
        if self._video is not None:
            self._video["container"].close()
            self._video = None


def read_lerobot_episode(path: Path, index: int) -> dict[str, Any]:
    """One episode of an export read back (:class:`ExportReader`)."""
    reader = ExportReader(path)
    try:
        return reader.episode(index)
    finally:
        reader.close()


def check_lerobot_export(path: Path, root: Path, progress: bool = True) -> LeRobotCheck:
    """Compares the export at ``path`` with the dataset ``root`` it came from, frame by frame,
    and replays every episode's exported actions in the env."""
    import gymnasium

    import d2a_bench  # noqa: F401  (registers the env ids)

    folders = {f.name: f for f in episode_folders(Path(root))}
    reader = ExportReader(Path(path))
    info = reader.info
    env = gymnasium.make(info["d2a_bench"]["env_id"])
    state_bad = depth_bad = rgb_worst = frames = 0
    replay_bad: list[str] = []
    try:
        for index in tqdm(range(info["total_episodes"]), desc="check", disable=not progress, unit="ep"):
            got = reader.episode(index)
            folder = folders[got["meta"]["d2a/source_episode"]]
            ep = read_episode(folder)
            n = ep.rgb.shape[0]
            frames += n
            state, action = state_and_action(ep)
            same = (got["observation.state"] == state).all(axis=1) & (got["action"] == action).all(axis=1)
            state_bad += int(n - same.sum()) + abs(len(got["action"]) - n)
            depth_bad += int((got[DEPTH_KEY] != _depth_mm(folder)).sum())
            if got[RGB_KEY].shape != ep.rgb.shape:
                rgb_worst = 255
            else:
                rgb_worst = max(rgb_worst, int(np.abs(got[RGB_KEY].astype(np.int16) - ep.rgb).max()))
            success, _ = _replay(env, int(got["meta"]["d2a/seed"]), got["action"][:-1].astype(np.float32))
            if bool(success[-1]) != ep.success or not np.array_equal(success, got["success"]):
                replay_bad.append(f"episode {index} ({folder.name}, seed {ep.seed})")
    finally:
        env.close()
        reader.close()
    return LeRobotCheck(info["total_episodes"], frames, state_bad, depth_bad, rgb_worst, replay_bad)

"""Reading a LeRobot export back (pyarrow and PyAV, not LeRobot) and checking it against the
dataset it came from: every frame's state, action, depth, mask and RGB, and every episode's
success replayed from the exported actions."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from d2a_bench.dataset.lerobot_export import replay
from d2a_bench.dataset.lerobot_features import (
    DEPTH_KEY,
    MASK_KEY,
    RGB_KEY,
    DepthEncoding,
    decode_mask_rle,
    depth_frames,
    require_pyarrow,
    state_and_action,
)
from d2a_bench.dataset.reader import episode_folders, read_episode


@dataclass(frozen=True)
class LeRobotCheck:
    """What :func:`check_lerobot_export` found: every figure against the source dataset."""

    episodes: int
    frames: int
    state_action_mismatches: int
    """Frames whose state or action differs from the recorded one in any bit."""
    depth_mismatched_pixels: int
    """Pixels whose depth differs from the source's, encoded as the export encodes it."""
    mask_mismatched_pixels: int
    rgb_max_abs_vs_dataset: int
    """Largest pixel difference between the export's decoded video and the dataset's (0: the same stream)."""
    replay_mismatches: list[str]
    """Episodes whose success, replaying the export's actions, differs from the recorded one."""

    @property
    def ok(self) -> bool:
        return not (
            self.state_action_mismatches
            or self.depth_mismatched_pixels
            or self.mask_mismatched_pixels
            or self.rgb_max_abs_vs_dataset
            or self.replay_mismatches
        )


class ExportReader:
    """Reads an export back with pyarrow and PyAV (not LeRobot), an episode at a time.

    It keeps the data file and the video decoder it last used, so reading the episodes in
    order reads every file once and decodes every video once."""

    def __init__(self, path: Path) -> None:
        require_pyarrow()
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
        """Episode ``index``'s frames as arrays (depth (N, H, W, 3) uint8 as its PNGs hold
        it, the mask (N, H, W) bool, RGB from its video span) and, under ``meta``, its row of
        ``meta/episodes``."""
        from PIL import Image

        ep = self.episodes[index]
        data = self._rows(ep)
        out: dict[str, Any] = {k: np.asarray(v) for k, v in data.items() if k not in (DEPTH_KEY, MASK_KEY)}
        out[DEPTH_KEY] = np.stack([np.asarray(Image.open(io.BytesIO(d["bytes"]))) for d in data[DEPTH_KEY]])
        out[MASK_KEY] = np.stack([decode_mask_rle(text) for text in data[MASK_KEY]])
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
    depth = DepthEncoding(**{k: info["features"][DEPTH_KEY]["info"][k] for k in ("near_m", "far_m")})
    state_bad = depth_bad = mask_bad = rgb_worst = frames = 0
    replay_bad: list[str] = []
    try:
        for index in tqdm(range(info["total_episodes"]), desc="check", disable=not progress, unit="ep"):
            got = reader.episode(index)
            folder = folders[got["meta"]["d2a/source_episode"]]
            ep = read_episode(folder)
            n = ep.n_frames
            frames += n
            state, action = state_and_action(ep)
            same = (got["observation.state"] == state).all(axis=1) & (got["action"] == action).all(axis=1)
            state_bad += int(n - same.sum()) + abs(len(got["action"]) - n)
            depth_bad += _differing(got[DEPTH_KEY], depth_frames(ep.depth_m, depth))
            mask_bad += _differing(got[MASK_KEY], ep.mask)
            if got[RGB_KEY].shape != ep.rgb.shape:
                rgb_worst = 255
            else:
                rgb_worst = max(rgb_worst, int(np.abs(got[RGB_KEY].astype(np.int16) - ep.rgb).max()))
            success, _ = replay(env, int(got["meta"]["d2a/seed"]), got["action"][:-1].astype(np.float32))
            if bool(success[-1]) != ep.success or not np.array_equal(success, got["success"]):
                replay_bad.append(f"episode {index} ({folder.name}, seed {ep.seed})")
    finally:
        env.close()
        reader.close()
    return LeRobotCheck(info["total_episodes"], frames, state_bad, depth_bad, mask_bad, rgb_worst, replay_bad)


def _differing(got: NDArray[Any], want: NDArray[Any]) -> int:
    """Pixels (of every frame, any channel) that differ; all of them when the shapes do."""
    if got.shape != want.shape:
        return int(want.shape[0] * want.shape[1] * want.shape[2])
    diff = got != want
    return int(diff.any(axis=-1).sum() if diff.ndim == 4 else diff.sum())

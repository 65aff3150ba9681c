"""Writing a LeRobot export's files: the frame tables (``data/``), the videos (``videos/``, the
episodes' own H.264 packets appended, remuxed, never re-encoded) and ``meta/``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from d2a_bench.dataset.lerobot_features import (
    CHUNK_SIZE,
    DATA_FILE_MB,
    RGB_KEY,
    VIDEO_FILE_MB,
    require_pyarrow,
)
from d2a_bench.dataset.lerobot_stats import jsonable, pool_stats
from d2a_bench.errors import DatasetError


class VideoFile:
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


class DataFiles:
    """``data/chunk-XXX/file-XXX.parquet``: frame rows, a new file once one passes DATA_FILE_MB."""

    def __init__(self, dest: Path, schema: Any) -> None:
        self.dest, self.schema = dest, schema
        self.where = (0, 0)
        self.rows: list[dict[str, Any]] = []
        self.bytes = 0

    def add(self, rows: list[dict[str, Any]], size: int) -> tuple[int, int]:
        """Adds an episode's rows; the (chunk, file) they went to."""
        where = self.where
        self.rows += rows
        self.bytes += size
        if self.bytes > DATA_FILE_MB * 1e6:
            self.flush()
            self.where = next_file(self.where)
        return where

    def flush(self) -> None:
        if self.rows:
            pa = require_pyarrow()
            import pyarrow.parquet as pq

            path = self.dest / file_path("data", self.where, "parquet")
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(pa.Table.from_pylist(self.rows, schema=self.schema), path)
        self.rows, self.bytes = [], 0


class VideoFiles:
    """``videos/<RGB_KEY>/chunk-XXX/file-XXX.mp4``: episodes' streams, a new file past VIDEO_FILE_MB."""

    def __init__(self, dest: Path) -> None:
        self.dest = dest
        self.where = (0, 0)
        self.current: VideoFile | None = None

    def add(self, mp4: Path, n_frames: int, fps: float) -> tuple[tuple[int, int], float, float]:
        """Appends an episode's video; (chunk, file), from and to timestamps [s]."""
        import av

        if self.current is not None and self.current.bytes > VIDEO_FILE_MB * 1e6:
            self.current.close()
            self.current, self.where = None, next_file(self.where)
        if self.current is None:
            with av.open(str(mp4)) as first:
                path = self.dest / file_path(f"videos/{RGB_KEY}", self.where, "mp4")
                self.current = VideoFile(path, first.streams.video[0])
        return (self.where, *self.current.append(mp4, n_frames, fps))

    def close(self) -> None:
        if self.current is not None:
            self.current.close()


def file_path(kind: str, where: tuple[int, int], ext: str) -> str:
    return f"{kind}/chunk-{where[0]:03d}/file-{where[1]:03d}.{ext}"


def next_file(where: tuple[int, int]) -> tuple[int, int]:
    chunk, file = where
    return (chunk + 1, 0) if file == CHUNK_SIZE - 1 else (chunk, file + 1)


def write_meta(
    dest: Path,
    episodes: list[dict[str, Any]],
    tasks: dict[str, int],
    stats: list[dict[str, Any]],
    info: dict[str, Any],
) -> None:
    """``meta/``: the episodes table, the tasks, the pooled statistics and ``info.json``."""
    pa = require_pyarrow()
    import pyarrow.parquet as pq

    meta = dest / "meta"
    (meta / "episodes/chunk-000").mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(episodes), meta / "episodes/chunk-000/file-000.parquet")
    write_tasks(pa, pq, tasks, meta / "tasks.parquet")
    pooled = {k: pool_stats([s[k] for s in stats]) for k in stats[0]}
    (meta / "stats.json").write_text(json.dumps(jsonable(pooled), indent=1))
    (meta / "info.json").write_text(json.dumps(info, indent=4))


def write_tasks(pa: Any, pq: Any, tasks: dict[str, int], path: Path) -> None:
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

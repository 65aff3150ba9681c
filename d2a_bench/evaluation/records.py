"""The per-case records of an evaluation folder, and the wall time of every run that wrote them.

Each finished shard writes its records to ``DIR/shards/cases-A-B.jsonl`` in one
atomic rename. A case appears in at most one file: before a case is scored
again (its inputs changed, or ``--force``), its old record leaves its file.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Collection
from pathlib import Path
from typing import Any

from d2a_bench.outdir import write_json, write_text_atomically

SHARDS_DIR = "shards"
RUNS_FILE = "runs.json"
"""Wall time of every ``evaluate`` run on the folder, killed ones included."""


def _record_files(out: Path) -> list[Path]:
    return [f for f in sorted((out / SHARDS_DIR).glob("cases-*.jsonl")) if f.is_file()]


def _read_records(path: Path) -> list[dict[str, Any]]:
    records = []
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
            int(record["index"])
        except (ValueError, KeyError, TypeError):
            continue  # a line cut short by a killed run
        records.append(record)
    return records


def finished_records(out: Path) -> dict[int, dict[str, Any]]:
    """Every case record on disk, by case index."""
    return {int(r["index"]): r for path in _record_files(out) for r in _read_records(path)}


def forget_records(out: Path, indices: Collection[int]) -> None:
    """Removes the records of ``indices`` from their files (a file left empty goes)."""
    if not indices:
        return
    for path in _record_files(out):
        records = _read_records(path)
        kept = [r for r in records if int(r["index"]) not in indices]
        if len(kept) == len(records):
            continue
        if kept:
            write_text_atomically(path, "".join(json.dumps(r) + "\n" for r in kept))
        else:
            path.unlink()


def write_shard_records(out: Path, label: str, records: list[dict[str, Any]]) -> None:
    (out / SHARDS_DIR).mkdir(exist_ok=True)
    write_text_atomically(
        out / SHARDS_DIR / f"cases-{label}.jsonl", "".join(json.dumps(r) + "\n" for r in records)
    )


class RunClock:
    """Keeps ``DIR/runs.json`` up to date with this run's wall time (after every shard).

    A run that is killed keeps the time up to its last finished shard, so
    :meth:`total_s` counts every run that contributed records.
    """

    def __init__(self, out: Path) -> None:
        self._path = out / RUNS_FILE
        self._started = time.perf_counter()
        self._earlier: list[dict[str, Any]] = []
        # No earlier run, or a file this version cannot read: this run counts alone.
        with contextlib.suppress(OSError, ValueError, KeyError, TypeError, AttributeError):
            self._earlier = [
                {"wall_s": float(r["wall_s"]), "cases": int(r.get("cases", 0))}
                for r in json.loads(self._path.read_text())["runs"]
            ]
        self._cases = 0

    def elapsed_s(self) -> float:
        """Wall time of this run so far [s]."""
        return time.perf_counter() - self._started

    def total_s(self) -> float:
        """Wall time of every run on the folder, this one included [s]."""
        return sum(r["wall_s"] for r in self._earlier) + self.elapsed_s()

    @property
    def n_runs(self) -> int:
        return len(self._earlier) + 1

    def tick(self, cases: int = 0) -> None:
        """Records this run's wall time so far, and ``cases`` more scored cases."""
        self._cases += cases
        write_json(self._path, {"runs": [*self._earlier, {"wall_s": self.elapsed_s(), "cases": self._cases}]})

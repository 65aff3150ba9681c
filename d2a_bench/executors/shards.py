"""Shards: the unit of work every executor schedules.

A shard is a block of episode indices (seeds ``S + i``). Blocks are aligned to
the shard size (block ``k`` holds indices ``k*size .. (k+1)*size - 1``), so a
re-run after a crash plans the same blocks, less what is already on disk.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from d2a_bench.checks import check_count


@dataclass(frozen=True)
class Shard:
    """Indices of one task, in increasing order (never empty)."""

    indices: tuple[int, ...]

    @property
    def label(self) -> str:
        """``first-last``, zero-padded: names the shard's output files and its errors."""
        return f"{self.indices[0]:06d}-{self.indices[-1]:06d}"

    @property
    def size(self) -> int:
        """Number of indices."""
        return len(self.indices)


def plan_shards(todo: Iterable[int], size: int) -> list[Shard]:
    """Groups the indices still to do into aligned blocks of at most ``size``.

    Raises:
        InvalidArgumentError: for a size below 1.
    """
    check_count("--shard-size", size)
    blocks: dict[int, list[int]] = {}
    for i in sorted(set(todo)):
        blocks.setdefault(i // size, []).append(i)
    return [Shard(tuple(block)) for _, block in sorted(blocks.items())]

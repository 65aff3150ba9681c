"""Content hashes of files: dataset checksums, checkpoint digests, what an evaluation scored."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path


def file_sha256(path: Path) -> str:
    """The sha256 of a file's bytes, as 64 hex digits (read in 1 MiB blocks)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def files_digest(root: Path, paths: Iterable[Path]) -> str:
    """A short hash of several files: their names relative to ``root`` and their contents.

    A file that is added, removed, renamed or edited changes the digest.
    """
    h = hashlib.sha256()
    for path in sorted(paths):
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + file_sha256(path).encode())
    return h.hexdigest()[:16]

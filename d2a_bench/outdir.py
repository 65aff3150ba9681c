"""Output folders that d2a-bench owns: claimed by an identity file, resumed, never clobbered."""

from __future__ import annotations

import json
import os
import shutil
import socket
from pathlib import Path
from typing import Any

from d2a_bench.errors import DatasetError


def _writer_tag() -> str:
    """Tells writers apart on a shared filesystem: host and process."""
    return f"{socket.gethostname()}-{os.getpid()}"


def write_json(path: Path, data: Any) -> None:
    """Writes JSON atomically (temporary file, then rename)."""
    write_text_atomically(path, json.dumps(data, indent=1))


def write_text_atomically(path: Path, text: str) -> None:
    """Writes ``text`` to a temporary sibling, then renames it onto ``path``."""
    tmp = path.with_name(f".{path.name}.tmp-{_writer_tag()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def claim(root: Path, identity_file: str, wanted: dict[str, Any], kind: str) -> None:
    """Creates ``root`` for this output, or checks that an existing one holds the same output.

    Args:
        root: The output folder.
        identity_file: Name of the file inside it that records what it holds.
        wanted: The identity of what is about to be written (JSON-ready).
        kind: What the folder holds, for messages ("dataset", "case set").

    Raises:
        DatasetError: if the folder cannot be written, is not empty and not a
            d2a-bench output, or holds an output with another identity.
    """
    if root.exists() and not root.is_dir():
        raise DatasetError(f"{root} exists and is not a folder; choose another --out")
    ident = root / identity_file
    if root.is_dir() and any(root.iterdir()):
        if not ident.is_file():
            raise DatasetError(
                f"{root} is not empty and is not a d2a-bench {kind} (no {identity_file}); "
                "choose an empty or new --out folder"
            )
        try:
            found = json.loads(ident.read_text())
        except (OSError, ValueError) as exc:
            raise DatasetError(f"{ident} is unreadable ({exc}); choose another --out folder") from exc
        for key, value in wanted.items():
            if found.get(key) != value:
                shown = "" if isinstance(value, dict) else f" ({found.get(key)!r} there, {value!r} asked)"
                raise DatasetError(
                    f"{root} holds {_a(kind)} with another {key}{shown}; use a new --out folder for this one"
                )
    else:
        try:
            root.mkdir(parents=True, exist_ok=True)
            write_json(ident, wanted)
        except OSError as exc:
            raise DatasetError(f"cannot write to {root} ({exc.strerror}); choose a writable --out") from exc
    remove_stale_temporaries(root)


def is_fresh(root: Path) -> bool:
    """Whether ``root`` is new or empty: what :func:`release_claim` may take back after a refusal."""
    return not root.exists() or (root.is_dir() and not any(root.iterdir()))


def release_claim(root: Path, identity_file: str) -> None:
    """Takes back a :func:`claim` of a folder that held nothing before and got nothing but empty
    folders since: the identity file goes, and the folder with it, so that the corrected command
    finds no output of another identity there. Anything else in it is left alone."""
    if root.is_dir() and not any(p.is_file() and p != root / identity_file for p in root.rglob("*")):
        shutil.rmtree(root)


def _a(noun: str) -> str:
    return f"{'an' if noun[:1] in 'aeiou' else 'a'} {noun}"


def remove_stale_temporaries(folder: Path) -> None:
    """Deletes what killed writers left (``.NAME.tmp-HOST-PID`` entries); only when no writer runs."""
    if not folder.is_dir():
        return
    for stale in folder.glob(".*.tmp-*"):
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            stale.unlink(missing_ok=True)


def temporary_sibling(final: Path) -> Path:
    """An empty temporary folder beside ``final``, to be renamed onto it when complete."""
    tmp = final.with_name(f".{final.name}.tmp-{_writer_tag()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    return tmp


def commit(tmp: Path, final: Path) -> None:
    """Moves a finished temporary folder into place, replacing an older one."""
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)

"""The C allocator's handling of large blocks, set once for d2a-bench's own processes.

glibc's ``malloc`` serves a block above ``M_MMAP_THRESHOLD`` (128 KiB, raised on the fly to at
most 32 MiB) with a fresh ``mmap`` and gives it back to the kernel when freed, and trims the top
of its heap above ``M_TRIM_THRESHOLD``. A generated video's decode makes tensors of about 50 MB
a frame batch (48 frames of 64 channels at 64x64, float32); each was mapped, faulted in page by
page (zeroed by the kernel, counted as system CPU time) and unmapped again, every call. Keeping
freed memory in the heap for reuse cut the frame decoder's CPU time from 1.04 to 0.42 s a video
(float32, 1 thread, ``benchmarks/bench_unet_speed.py``, issue 28), and a case's generation on
``standard`` from 1.06 to 0.83 s (its scoring from 1.02 to 0.95), and left a training step as it
was. The price is that a process keeps its peak memory until it ends, which the evaluation and
training workers do anyway.

:func:`keep_freed_memory` is called by the command line and in every executor worker, never on
``import d2a_bench``: a library's user keeps their process's allocator as they set it. Set
``D2A_MALLOC=default`` to leave glibc's own settings everywhere.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
KEEP_BYTES = 1 << 30
"""Blocks up to this size come from the heap and freed memory up to it stays there (1 GiB)."""


@functools.cache
def keep_freed_memory() -> bool:
    """Sets glibc's mmap and trim thresholds to :data:`KEEP_BYTES` in this process (once); returns
    whether they are set: False under ``D2A_MALLOC=default`` or with another C library."""
    if os.environ.get("D2A_MALLOC", "") == "default":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:  # no C library by that name (not Linux/glibc): nothing to set
        return False
    mallopt = getattr(libc, "mallopt", None)  # glibc's; others lack it or return 0
    return mallopt is not None and all(
        mallopt(p, KEEP_BYTES) == 1 for p in (_M_MMAP_THRESHOLD, _M_TRIM_THRESHOLD)
    )

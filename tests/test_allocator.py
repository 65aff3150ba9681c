"""The allocator setting: applied once where the C library has it, never under D2A_MALLOC=default."""

from __future__ import annotations

import subprocess
import sys

import pytest

SCRIPT = """
from d2a_bench import allocator
print(allocator.keep_freed_memory(), allocator.keep_freed_memory())
"""


@pytest.mark.parametrize("setting", ["", "default"])
def test_keep_freed_memory_is_set_once_unless_asked_not_to(setting, monkeypatch):
    """In a fresh process (the setting is process-wide): glibc's thresholds are set (True, twice:
    the second call only reports), and ``D2A_MALLOC=default`` leaves them (False)."""
    monkeypatch.setenv("D2A_MALLOC", setting)
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True).stdout
    import platform

    expected = "False False" if setting == "default" or platform.libc_ver()[0] != "glibc" else "True True"
    assert out.split() == expected.split()

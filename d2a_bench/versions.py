"""Versions of everything that changes what an episode looks like."""

from __future__ import annotations

import platform
from importlib import metadata

_PACKAGES = (
    "d2a-bench",
    "mujoco",
    "mink",
    "gymnasium",
    "gymnasium-robotics",
    "numpy",
    "daqp",
    "av",
)


def versions() -> dict[str, str]:
    """Package versions and the Python version, recorded in datasets and results."""
    found = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found

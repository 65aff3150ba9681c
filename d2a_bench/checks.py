"""Checks of user-given counts and seeds, shared by every command."""

from __future__ import annotations

from typing import Any

import numpy as np

from d2a_bench.errors import InvalidArgumentError


def check_count(name: str, value: Any, minimum: int = 1) -> int:
    """Counts from the command line or from code must be integers >= minimum."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InvalidArgumentError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_seed(seed: Any) -> int:
    """A seed must be a non-negative integer (numpy's generators need one)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidArgumentError(f"a seed is a non-negative integer, got {seed!r}")
    return int(seed)

"""A strict reader for one mapping of a YAML file.

Every value is fetched through a typed accessor that names the key's full path
and the file in its error; :meth:`Section.close` rejects keys nobody asked for
(usually misspellings).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from d2a_bench.errors import ConfigError


class Section:
    """Reads one mapping of the YAML file, remembering where it is for errors."""

    def __init__(self, data: Any, where: str, source: str) -> None:
        if not isinstance(data, Mapping):
            raise ConfigError(f"{source}: '{where}' must be a mapping, got {type(data).__name__}")
        self._data = dict(data)
        self._where = where
        self._source = source
        self._used: set[str] = set()

    def names(self) -> list[str]:
        """The keys present, in file order."""
        return list(self._data)

    def __contains__(self, key: str) -> bool:
        return key in self._data

    def _key(self, key: str) -> str:
        return f"{self._where}.{key}" if self._where else key

    def fail(self, key: str, message: str) -> ConfigError:
        return ConfigError(f"{self._source}: key '{self._key(key)}' {message}")

    def raw(self, key: str, default: Any = ...) -> Any:
        self._used.add(key)
        if key not in self._data:
            if default is ...:
                near = difflib.get_close_matches(key, [k for k in self._data if isinstance(k, str)], 1)
                hint = f" ('{self._key(near[0])}' is there: misspelt?)" if near else ""
                raise self.fail(key, f"is missing{hint}")
            return default
        return self._data[key]

    def section(self, key: str) -> Section:
        return Section(self.raw(key), self._key(key), self._source)

    def number(self, key: str, default: Any = ..., *, positive: bool = False) -> float:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, got {value!r}")
        if positive and value <= 0:
            raise self.fail(key, f"must be positive, got {value!r}")
        return float(value)

    def integer(self, key: str, default: Any = ..., *, minimum: int = 0) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, got {value!r}")
        if value < minimum:
            raise self.fail(key, f"must be at least {minimum}, got {value}")
        return value

    def flag(self, key: str, default: Any = ...) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, got {value!r}")
        return value

    def text(self, key: str, default: Any = ..., *, choices: tuple[str, ...] = ()) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, got {value!r}")
        if choices and value not in choices:
            raise self.fail(key, f"must be one of {', '.join(choices)}; got {value!r}")
        return value

    def vector(self, key: str, length: int) -> tuple[float, ...]:
        value = self.raw(key)
        ok = isinstance(value, (list, tuple)) and len(value) == length
        if not ok or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise self.fail(key, f"must be a list of {length} numbers, got {value!r}")
        return tuple(float(v) for v in value)

    def interval(self, key: str, *, positive: bool = False) -> tuple[float, float]:
        """A ``[low, high]`` pair with ``low <= high``."""
        low, high = self.vector(key, 2)
        if low > high:
            raise self.fail(key, f"must be [low, high] with low <= high, got [{low}, {high}]")
        if positive and low <= 0:
            raise self.fail(key, f"must be positive, got [{low}, {high}]")
        return low, high

    def close(self) -> None:
        """Rejects the keys no accessor asked for, suggesting the known key nearest each."""
        unknown = sorted(set(self._data) - self._used, key=str)
        if unknown:
            near = difflib.get_close_matches(str(unknown[0]), sorted(self._used), 1)
            hint = (
                f"did you mean '{self._key(near[0])}'?" if near else f"known: {', '.join(sorted(self._used))}"
            )
            raise self.fail(str(unknown[0]), f"is not a known setting; {hint}")


def read_yaml(path: Path) -> Any:
    """The parsed content of a YAML file.

    Raises:
        ConfigError: naming the file: missing, unreadable, or not YAML.
    """
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot be read ({exc})") from exc

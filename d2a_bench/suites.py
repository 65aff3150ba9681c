"""Benchmark suites from ``benchmarks.yaml``: fixed, seeded lists of cases."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from d2a_bench.errors import ConfigError, InvalidArgumentError
from d2a_bench.paths import benchmarks_file
from d2a_bench.registration import get_env_config
from d2a_bench.yaml_section import Section

SCHEMA = "d2a-bench/benchmarks/1"


@dataclass(frozen=True)
class Bounds:
    """What ``d2a-bench check`` accepts of one method's success rate on a suite."""

    min_success: float | None = None
    max_success: float | None = None
    options: tuple[tuple[str, str], ...] = ()
    """``--method-option`` pairs the check runs the method with."""

    def broken_by(self, success_rate: float) -> str | None:
        """Why ``success_rate`` breaks these bounds, or None."""
        if self.min_success is not None and success_rate < self.min_success:
            return f"success {success_rate:.3f} < min_success {self.min_success:.3f}"
        if self.max_success is not None and success_rate > self.max_success:
            return f"success {success_rate:.3f} > max_success {self.max_success:.3f}"
        return None


@dataclass(frozen=True)
class Suite:
    """Case i of a suite replays seed ``seed + i`` of ``env_id``."""

    name: str
    env_id: str
    seed: int
    episodes: int
    methods: dict[str, Bounds]
    """The methods ``d2a-bench check`` runs on this suite, with their bounds."""


def load_suites(path: str | Path | None = None) -> dict[str, Suite]:
    """Every suite in a benchmarks file (the shipped one by default).

    Raises:
        ConfigError: naming the file and key of anything malformed.
    """
    path = Path(path) if path else benchmarks_file()
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot be read as YAML ({exc})") from exc
    top = Section(data, "", str(path))
    if top.text("schema") != SCHEMA:
        raise top.fail("schema", f"must be {SCHEMA!r}")
    section = top.section("suites")
    suites = {}
    for name in section.names():
        sec = section.section(name)
        methods = {}
        methods_sec = sec.section("methods") if "methods" in sec else None
        for method in methods_sec.names() if methods_sec else []:
            assert methods_sec is not None
            m = methods_sec.section(method)
            low, high = m.raw("min_success", None), m.raw("max_success", None)
            bounds = Bounds(
                None if low is None else m.number("min_success"),
                None if high is None else m.number("max_success"),
                tuple((str(k), str(v)) for k, v in (m.raw("options", {}) or {}).items()),
            )
            for key, value in (("min_success", bounds.min_success), ("max_success", bounds.max_success)):
                if value is not None and not 0.0 <= value <= 1.0:
                    raise m.fail(key, f"must be a success rate in [0, 1], got {value}")
            m.close()
            methods[method] = bounds
        suite = Suite(name, sec.text("env"), sec.integer("seed"), sec.integer("episodes", minimum=1), methods)
        sec.close()
        get_env_config(suite.env_id)  # unknown env ids fail here, listing the known ones
        suites[name] = suite
    top.close()
    return suites


def get_suite(name: str, path: str | Path | None = None) -> Suite:
    suites = load_suites(path)
    if name not in suites:
        raise InvalidArgumentError(f"unknown suite {name!r}; known suites: {', '.join(sorted(suites))}")
    return suites[name]

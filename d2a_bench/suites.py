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
class Suite:
    """Case i of a suite replays seed ``seed + i`` of ``env_id``."""

    name: str
    env_id: str
    seed: int
    episodes: int
    floors: dict[str, float]
    """Least success rate per method that ``d2a-bench check`` accepts."""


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
        floors_sec = sec.section("floors")
        floors = {m: floors_sec.number(m) for m in floors_sec.names()}
        suite = Suite(name, sec.text("env"), sec.integer("seed"), sec.integer("episodes", minimum=1), floors)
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

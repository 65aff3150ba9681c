"""Benchmark suites from benchmarks.yaml."""

from __future__ import annotations

import pytest

from d2a_bench.errors import ConfigError, InvalidArgumentError
from d2a_bench.suites import get_suite, load_suites


def test_shipped_suites_load():
    """The shipped file defines smoke and standard suites on registered envs, seeds apart from training."""
    suites = load_suites()
    assert {"smoke", "standard"} <= set(suites)
    assert all(s.seed >= 1_000_000 for s in suites.values())
    assert suites["standard"].episodes == 100


def test_unknown_suite_lists_the_known_ones():
    """Asking for a suite that does not exist names the ones that do."""
    with pytest.raises(InvalidArgumentError, match="smoke"):
        get_suite("nightly")


def test_malformed_file_names_the_key(tmp_path):
    """A suite without a seed is reported with its key."""
    bad = tmp_path / "b.yaml"
    bad.write_text("schema: d2a-bench/benchmarks/1\nsuites:\n  s: {env: D2A-PickPlace-v0, episodes: 2}\n")
    with pytest.raises(ConfigError, match=r"suites\.s\.seed"):
        load_suites(bad)

"""Shared fixtures: envs that close themselves, and one small dataset per session."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

import d2a_bench
from d2a_bench.dataset.generate import generate_dataset

ENV_IDS = d2a_bench.known_env_ids()
DEFAULT_ENV = "D2A-PickPlace-v0"


@pytest.fixture
def make():
    """Makes envs by id and closes them after the test."""
    made = []

    def _make(env_id: str = DEFAULT_ENV, **kwargs):
        env = d2a_bench.make_env(env_id, **kwargs)
        made.append(env)
        return env

    yield _make
    for env in made:
        env.close()


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Three episodes of the default env, seeds 100..102, generated once."""
    root = tmp_path_factory.mktemp("data") / "ds"
    generate_dataset(DEFAULT_ENV, 3, 100, root, workers=1, progress=False)
    yield root

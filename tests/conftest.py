"""Shared fixtures: envs that close themselves, and one small dataset per session."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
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


EXTERNAL_SEED = 3_000_000
"""The seed of the exported cases behind ``exported_with_videos`` (test_evaluate's SEED)."""


@pytest.fixture(scope="session")
def exported_with_videos(tmp_path_factory):
    """Two exported cases with a static video (the first frame repeated) written into each case folder."""
    from d2a_bench.cases.export import export_cases
    from d2a_bench.cases.io import read_case
    from d2a_bench.video import write_mp4

    root = tmp_path_factory.mktemp("external") / "cases"
    export_cases("D2A-PickPlace-v0", 2, EXTERNAL_SEED, root, progress=False)
    for name in ("case_0000", "case_0001"):
        case = read_case(root / name)
        write_mp4(root / name / "rgb.mp4", np.repeat(case.first_rgb[None], case.n_frames, 0), case.fps)
    return root

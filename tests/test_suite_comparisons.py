"""Issue 47's drivers: ``benchmarks/mix_rows.py`` and ``benchmarks/suite_comparisons.py``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def scripts():
    sys.path.insert(0, str(BENCH))
    try:
        import mix_rows
        import suite_comparisons
    finally:
        sys.path.remove(str(BENCH))
    return mix_rows, suite_comparisons


def test_every_rows_commands_parse_and_name_a_registered_variant(scripts):
    """The rows' train command lines are ones ``d2a-bench`` accepts, every row names a variant of
    the registry with the modality its judge reads, and only the judge swap trains nothing."""
    from d2a_bench.cli import build_parser
    from d2a_bench.generator.variants import VARIANTS

    mix_rows, comparisons = scripts
    args = argparse.Namespace(
        data="data/mix2000", val="data/mixval100", work="w", steps=14000, val_cases=40, val_every=None
    )
    for name, row in mix_rows.ROWS.items():
        assert row.variant in VARIANTS and row.judge in ("rgb", "rgbd")
        parsed = build_parser().parse_args(mix_rows.train_argv(args, name))
        assert parsed.variant == row.variant and parsed.steps == 14000
        assert parsed.val_every == (1000 if name == "full" else 2000)
        assert VARIANTS[row.variant].depth or row.judge == "rgb"
        assert row.trains == (name != "full-rgb-judge")
    assert mix_rows.checkpoint(args, "full-rgb-judge") == mix_rows.checkpoint(args, "full")
    claimed = comparisons.DEPTH_ROWS + comparisons.FLAT_ROWS + comparisons.TABLE3 + comparisons.BASELINES
    assert set(claimed) <= set(mix_rows.ROWS)

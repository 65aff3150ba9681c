"""The per-claim statistics of ``benchmarks/suite_comparisons.py`` (issue 47's verdicts)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def comparisons():
    sys.path.insert(0, str(BENCH))
    try:
        import suite_comparisons
    finally:
        sys.path.remove(str(BENCH))
    return suite_comparisons


def _run(successes: list[bool], reasons: list[str | None] | None = None) -> dict:
    reasons = reasons or [None] * len(successes)
    cases = [
        {"seed": 100 + i, "success": s, "reason": r}
        for i, (s, r) in enumerate(zip(successes, reasons, strict=True))
    ]
    return {"cases": cases, "success_rate": sum(successes) / len(successes)}


def test_spearman_reads_ranks_with_ties_and_a_permutation_p(comparisons):
    rho, p = comparisons.spearman([1, 2, 3, 4, 5, 6], [10, 20, 30, 40, 50, 60])
    assert rho == pytest.approx(1.0) and p == pytest.approx(2 / 720, abs=0.002)  # 2 of 6! orders
    rho, _ = comparisons.spearman([1, 2, 3, 4], [4, 3, 2, 1])
    assert rho == pytest.approx(-1.0)
    rho, _ = comparisons.spearman([1, 1, 2, 3], [5, 6, 7, 8])  # a tie: ranks 0.5, 0.5, 2, 3
    assert rho == pytest.approx(0.9486833, abs=1e-6)
    rho, p = comparisons.spearman([1, 1, 1], [1, 2, 3])
    assert p == 1.0 and rho != rho  # no ranking to correlate: NaN


def test_a_group_test_pairs_cases_and_counts_where_the_groups_differ(comparisons):
    docs = {
        "a1": _run([True, True, True, False]),
        "a2": _run([True, False, True, False]),
        "b1": _run([False, False, True, False]),
    }
    line = comparisons.group_test(docs, ("a1", "a2"), ("b1", "b9"), comparisons.success)
    # Per case: a means 1, .5, 1, 0 against b 0, 0, 1, 0: higher on 2 cases, lower on none.
    assert "higher on 2, lower on 0" in line and "p = 0.5" in line
    assert "a1 + a2: 5/8" in line and "b1: 1/4" in line and "not measured yet: b9" in line
    seeds = {100, 101}
    assert "over 2 cases" in comparisons.group_test(docs, ("a1",), ("b1",), comparisons.success, seeds)
    wrong = _run([False, False], ["placed on the wrong support", "dropped"])
    right = _run([False, False], ["dropped", "dropped"])
    line = comparisons.pair_test({"w": wrong, "r": right}, "w", "r", comparisons.wrong_support)
    assert "w 1/2" in line and "only w 1, only r 0, p = 1" in line


def test_every_rows_commands_parse_and_name_a_registered_variant(comparisons):
    """``mix_rows.py``'s train and evaluate command lines are ones ``d2a-bench`` accepts, every row
    names a variant of the registry, and only the judge swap trains nothing."""
    import argparse

    from d2a_bench.cli import build_parser
    from d2a_bench.generator.variants import VARIANTS

    mix_rows = sys.modules["mix_rows"]  # imported by suite_comparisons, from benchmarks/
    args = argparse.Namespace(
        data="data/mix2000", val="data/mixval100", work="w", steps=14000, val_cases=40, val_every=None
    )
    for name, row in mix_rows.ROWS.items():
        assert row.variant in VARIANTS and row.judge in ("rgb", "rgbd")
        parsed = build_parser().parse_args(mix_rows.train_argv(args, name))
        assert parsed.variant == row.variant and parsed.steps == 14000
        assert (VARIANTS[row.variant].depth or row.judge == "rgb") and row.trains == (
            name != "full-rgb-judge"
        )
    assert mix_rows.checkpoint(args, "full-rgb-judge") == mix_rows.checkpoint(args, "full")
    assert set(comparisons.DEPTH_ROWS + comparisons.FLAT_ROWS + comparisons.TABLE3) <= set(mix_rows.ROWS)

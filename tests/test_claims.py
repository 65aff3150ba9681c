"""Paired verdicts between runs (``d2a_bench.evaluation.claims``): what issue 47's claims are read with."""

from __future__ import annotations

import pytest

from d2a_bench.evaluation.claims import (
    case_flags,
    compare,
    rank_correlation,
    rate_text,
    succeeded,
    wrong_support,
)


def _run(successes: list[bool], reasons: list[str | None] | None = None) -> dict:
    reasons = reasons or [None] * len(successes)
    pairs = enumerate(zip(successes, reasons, strict=True))
    return {"cases": [{"seed": 100 + i, "success": s, "reason": r} for i, (s, r) in pairs]}


def test_rank_correlation_reads_ranks_with_ties_and_gives_a_permutation_p():
    """Spearman's rho over mean ranks, with a permutation p-value; no order gives NaN and p 1."""
    rho, p = rank_correlation([1, 2, 3, 4, 5, 6], [10, 20, 30, 40, 50, 60])
    assert rho == pytest.approx(1.0) and p == pytest.approx(2 / 720, abs=0.002)  # 2 of 6! orders
    assert rank_correlation([1, 2, 3, 4], [4, 3, 2, 1])[0] == pytest.approx(-1.0)
    rho, _ = rank_correlation([1, 1, 2, 3], [5, 6, 7, 8])  # a tie: ranks 0.5, 0.5, 2, 3
    assert rho == pytest.approx(0.9486833, abs=1e-6)
    rho, p = rank_correlation([1, 1, 1], [1, 2, 3])
    assert p == 1.0 and rho != rho
    with pytest.raises(ValueError, match="3 values against 2"):
        rank_correlation([1, 2, 3], [1, 2])


def test_groups_are_compared_case_by_case_on_their_mean():
    """A group's value on a case is its rows' mean; the sign test counts where the groups differ."""
    runs = {
        "a1": _run([True, True, True, False]),
        "a2": _run([True, False, True, False]),
        "b1": _run([False, False, True, False]),
    }
    found = compare(runs, ("a1", "a2"), ("b1", "b9"), succeeded)
    assert found is not None
    # Per case: a means 1, .5, 1, 0 against b 0, 0, 1, 0: higher on 2 cases, lower on none.
    assert (found.first_higher, found.first_lower, found.p_value) == (2, 0, 0.5)
    assert (found.first_hits, found.first_n, found.second_hits, found.second_n) == (5, 8, 1, 4)
    assert found.missing == ("b9",) and "not measured yet: b9" in found.describe()
    assert compare(runs, ("a1",), ("b1",), succeeded, seeds={100, 101}).cases == 2  # type: ignore[union-attr]
    assert compare(runs, ("a1",), ("b9",), succeeded) is None


def test_a_flag_only_counts_the_cases_that_can_say():
    """Two rows' wrong-support rates, paired; a flag that cannot say leaves the case out."""
    wrong = _run([False, False], ["placed on the wrong support", "dropped"])
    right = _run([False, False], ["dropped", "dropped"])
    found = compare({"w": wrong, "r": right}, ("w",), ("r",), wrong_support)
    assert found is not None and (found.first_higher, found.first_lower) == (1, 0)
    assert "w 1/2 = 50 %" in found.describe() and "p = 1" in found.describe()
    only_second = {"cases": [{"seed": 1, "x": None}, {"seed": 2, "x": True}]}
    assert case_flags(only_second, lambda c: c["x"]) == {2: True}
    assert rate_text(0, 0) == "n/a" and rate_text(1, 1).startswith("1/1 = 100 %")


def test_the_verdict_says_only_what_the_sign_test_allows():
    """Six cases all one way (p = 0.031) are a verdict either way round; five (p = 0.062) are not."""
    ahead, behind = _run([True] * 6), _run([False] * 6)
    assert compare({"a": ahead, "b": behind}, ("a",), ("b",), succeeded).verdict == "higher"  # type: ignore[union-attr]
    found = compare({"a": ahead, "b": behind}, ("b",), ("a",), succeeded)
    assert found is not None and found.verdict == "lower" and found.describe().endswith(": the first lower")
    five = {"a": _run([True] * 5 + [False]), "b": behind}
    found = compare(five, ("a",), ("b",), succeeded)
    assert found is not None and found.p_value > 0.05 and found.describe().endswith(": not told apart")

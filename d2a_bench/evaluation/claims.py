"""Paired verdicts between runs on the same cases: the statistics a claim is read with.

A claim puts one row (or group of rows) above another on some per-case yes / no: success,
``placed on the wrong support``, ``moved another object``. :func:`compare` pairs the runs case
by case (a group's value on a case is the mean over its rows), counts the cases where the first
side is higher and where it is lower, and gives the exact two-sided sign test on those; each
side's pooled rate comes with its Wilson interval. :func:`rank_correlation` tells whether two
suites order the rows alike. Pure functions of ``results.json`` documents (``d2a-bench
evaluate``'s); ``benchmarks/suite_comparisons.py`` prints them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from d2a_bench.evaluation.report import sign_test_p
from d2a_bench.metrics.scores import wilson_interval

CaseFlag = Callable[[Mapping[str, Any]], bool | None]
"""A per-case yes / no read from a case record (None: the case cannot say)."""


def succeeded(case: Mapping[str, Any]) -> bool | None:
    return bool(case["success"])


def wrong_support(case: Mapping[str, Any]) -> bool | None:
    return case.get("reason") == "placed on the wrong support"


def collided(case: Mapping[str, Any]) -> bool | None:
    # Collisions are tested first of the failures (``replay.FAILURES``): a collided replay says so.
    return case.get("reason") == "collided"


def moved_other_in_replay(case: Mapping[str, Any]) -> bool | None:
    value = case.get("replay_moved_other_object")
    return None if value is None else bool(value)


def wrong_object_in_video(case: Mapping[str, Any]) -> bool | None:
    value = case.get("wrong_object_moved_video")
    return None if value is None else bool(value)


def case_flags(run: Mapping[str, Any], flag: CaseFlag, seeds: Iterable[int] | None = None) -> dict[int, bool]:
    """seed -> ``flag`` over the run's cases that can say (within ``seeds`` when given)."""
    chosen = None if seeds is None else set(seeds)
    out = {}
    for case in run["cases"]:
        if chosen is not None and case["seed"] not in chosen:
            continue
        value = flag(case)
        if value is not None:
            out[int(case["seed"])] = value
    return out


def rate_text(hits: int, n: int) -> str:
    """``k/n = r % (low-high)`` with the Wilson 95 % interval; ``n/a`` for no cases."""
    if n == 0:
        return "n/a"
    low, high = wilson_interval(hits, n)
    return f"{hits}/{n} = {100 * hits / n:.0f} % ({100 * low:.0f}-{100 * high:.0f})"


@dataclass(frozen=True)
class Comparison:
    """Two sides (a row each, or groups of rows) on their shared cases."""

    first: tuple[str, ...]
    second: tuple[str, ...]
    cases: int
    """The cases every row of both sides can say about."""
    first_hits: int
    first_n: int
    """The first side's flags pooled over its rows and the shared cases."""
    second_hits: int
    second_n: int
    first_higher: int
    """Cases where the first side's mean flag is above the second's."""
    first_lower: int
    p_value: float
    """Exact two-sided sign test on ``first_higher`` against ``first_lower``."""
    missing: tuple[str, ...] = ()
    """Rows asked for that have no run (left out)."""

    @property
    def verdict(self) -> str:
        """What the test allows saying: the first side ``higher`` or ``lower`` (p < 0.05), else
        ``not told apart``."""
        if self.p_value < 0.05 and self.first_higher != self.first_lower:
            return "higher" if self.first_higher > self.first_lower else "lower"
        return "not told apart"

    def describe(self) -> str:
        """One line: both rates, the paired counts, the p-value and its verdict, what was left out."""
        left = f"; not measured yet: {', '.join(self.missing)}" if self.missing else ""
        pooled = " (pooled over rows)" if len(self.first) + len(self.second) > 2 else ""
        said = "not told apart" if self.verdict == "not told apart" else f"the first {self.verdict}"
        return (
            f"{' + '.join(self.first)} {rate_text(self.first_hits, self.first_n)} vs "
            f"{' + '.join(self.second)} {rate_text(self.second_hits, self.second_n)} over "
            f"{self.cases} cases{pooled}; the first higher on {self.first_higher}, lower on "
            f"{self.first_lower}, sign test p = {self.p_value:.2g}: {said}{left}"
        )


def compare(
    runs: Mapping[str, Mapping[str, Any]],
    first: Iterable[str],
    second: Iterable[str],
    flag: CaseFlag,
    seeds: Iterable[int] | None = None,
) -> Comparison | None:
    """``first`` against ``second`` (names of ``runs``) on ``flag``, paired over the cases every
    present row can say about (within ``seeds``). None when a side has no run at all."""
    first, second = tuple(first), tuple(second)
    a = [n for n in first if n in runs]
    b = [n for n in second if n in runs]
    missing = tuple(n for n in (*first, *second) if n not in runs)
    if not a or not b:
        return None
    per = {n: case_flags(runs[n], flag, seeds) for n in (*a, *b)}
    common = sorted(set.intersection(*(set(v) for v in per.values())))
    mean_a = {s: float(np.mean([per[n][s] for n in a])) for s in common}
    mean_b = {s: float(np.mean([per[n][s] for n in b])) for s in common}
    higher = sum(mean_a[s] > mean_b[s] for s in common)
    lower = sum(mean_a[s] < mean_b[s] for s in common)
    return Comparison(
        first=tuple(a),
        second=tuple(b),
        cases=len(common),
        first_hits=sum(per[n][s] for n in a for s in common),
        first_n=len(a) * len(common),
        second_hits=sum(per[n][s] for n in b for s in common),
        second_n=len(b) * len(common),
        first_higher=higher,
        first_lower=lower,
        p_value=sign_test_p(higher, lower),
        missing=missing,
    )


def _ranks(values: Iterable[float]) -> np.ndarray:
    """Ranks from 0, ties sharing their mean rank."""
    a = np.asarray(list(values), float)
    r = np.empty(len(a))
    r[a.argsort(kind="stable")] = np.arange(len(a), dtype=float)
    for value in np.unique(a):
        r[a == value] = r[a == value].mean()
    return r


def rank_correlation(
    x: Iterable[float], y: Iterable[float], draws: int = 100_000, seed: int = 0
) -> tuple[float, float]:
    """Spearman's rho (ties get their mean rank) and its two-sided permutation p-value from
    ``draws`` random orders of ``y`` (``seed``); (NaN, 1) where either side has no order.

    Raises:
        ValueError: for sides of different lengths.
    """
    rx, ry = _ranks(x), _ranks(y)
    if len(rx) != len(ry):
        raise ValueError(f"rank_correlation: {len(rx)} values against {len(ry)}")
    if rx.std() == 0 or ry.std() == 0:
        return float("nan"), 1.0
    rho = float(np.corrcoef(rx, ry)[0, 1])
    rng = np.random.default_rng(seed)
    shuffled = ry[np.argsort(rng.random((draws, len(ry))), axis=1)]
    sx = (rx - rx.mean()) / rx.std()
    sy = (shuffled - shuffled.mean(axis=1, keepdims=True)) / shuffled.std(axis=1, keepdims=True)
    null = (sx[None] * sy).mean(axis=1)
    return rho, float((np.abs(null) >= abs(rho) - 1e-12).mean())

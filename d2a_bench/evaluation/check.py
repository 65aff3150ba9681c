"""``d2a-bench check``: runs a suite's methods and compares their figures with the bounds."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from d2a_bench.errors import InvalidArgumentError
from d2a_bench.evaluation.runner import evaluate
from d2a_bench.suites import get_suite, load_groups


@dataclass(frozen=True)
class CheckResult:
    suite: str
    method: str
    """The entry's name in ``benchmarks.yaml`` (the method, or a name for it with another judge)."""
    success_rate: float
    n_cases: int
    n_errors: int
    figures: dict[str, float | None]
    """The other figures the suite bounds for this method, as measured."""
    broken: str | None
    """Why a bound is broken, or None."""


def run_check(
    suite_name: str,
    out: Path,
    *,
    benchmarks: str | Path | None = None,
    workers: int = 1,
    progress: bool = True,
) -> list[CheckResult]:
    """Evaluates every method the suite lists into ``out/<entry>/`` and checks its bounds.

    A group's name (``benchmarks.yaml``'s ``groups``) checks each of its suites, into ``out/<suite>/``.
    """
    groups = load_groups(benchmarks)
    if suite_name in groups:
        return [
            r
            for member in groups[suite_name]
            for r in run_check(
                member, Path(out) / member, benchmarks=benchmarks, workers=workers, progress=progress
            )
        ]
    try:
        suite = get_suite(suite_name, benchmarks)
    except InvalidArgumentError as exc:
        if not groups:
            raise
        raise InvalidArgumentError(f"{exc}; groups: {', '.join(sorted(groups))}") from None
    if not suite.methods:
        raise InvalidArgumentError(f"suite {suite_name!r} lists no methods to check")
    results = []
    for entry, bounds in suite.methods.items():
        doc: dict[str, Any] = evaluate(
            bounds.method or entry,
            Path(out) / entry,
            env_id=suite.env_id,
            episodes=suite.episodes,
            seed=suite.seed,
            suite=suite.name,
            method_options=dict(bounds.options),
            policy=bounds.policy,
            workers=workers,
            progress=progress,
        )
        results.append(
            CheckResult(
                suite.name,
                entry,
                doc["success_rate"],
                doc["n_cases"],
                doc["n_errors"],
                {b.figure: doc.get(b.figure) for b in bounds.limits if b.figure != "success"},
                bounds.broken_by(doc),
            )
        )
    return results

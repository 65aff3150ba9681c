"""The claims suites' instrument and what ships today, as tables, from kept results.

Reads ``RUNS/<suite>/<method>-<judge>.json`` (or ``.../results.json`` folders of that name, as
``d2a-bench evaluate --out RUNS/<suite>/<method>-<judge>`` writes them) and prints:

1. the instrument: per suite, ground truth (``oracle``) and every control with each judge,
   success with its Wilson 95 % interval and the failure reasons;
2. ``standard``'s ground truth degraded (``oracle-<kind>-<judge>``, as ``evaluate --method oracle
   --method-option degrade=<kind>`` scores it), each kind of ``--degrades`` with each judge;
3. the judges' error per joint on those videos against the demonstration (``demo_joint_err_rad``);
4. the generalisation gap: each method of ``--gap`` on every suite against its ``standard``
   run (different cases, so an unpaired comparison: the difference of rates with Newcombe's
   interval and Fisher's exact test).

    python benchmarks/suites_instrument.py RUNS [--judges rgbd rgb] [--gap ours first-frame]
        [--degrades autoencoder blur noise hold]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

SUITES = ("standard", "heights", "lookalikes", "obstacle", "hard")
METHODS = ("oracle", "first-frame", "mismatched", "decoy", "other-object")


def _load(runs: Path, suite: str, name: str) -> dict[str, Any] | None:
    for path in (runs / suite / f"{name}.json", runs / suite / name / "results.json"):
        if path.is_file():
            return json.loads(path.read_text())
    return None


def _wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _cell(doc: dict[str, Any] | None) -> str:
    if doc is None:
        return "not run"
    n = doc["n_cases"]
    k = round(doc["success_rate"] * n)
    lo, hi = _wilson(k, n)
    reasons = ", ".join(f"{r} {c}" for r, c in sorted(doc["failure_reasons"].items(), key=lambda x: -x[1]))
    return f"{k}/{n} ({100 * lo:.1f}-{100 * hi:.1f}); {reasons or 'no failure'}"


def _fisher_p(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided Fisher exact test of two proportions."""

    def comb(n: int, k: int) -> float:
        return math.comb(n, k) if 0 <= k <= n else 0

    total, ks = n1 + n2, k1 + k2
    denominator = comb(total, ks)

    def prob(x: int) -> float:
        return comb(n1, x) * comb(n2, ks - x) / denominator

    observed = prob(k1)
    lo, hi = max(0, ks - n2), min(ks, n1)
    return min(1.0, sum(prob(x) for x in range(lo, hi + 1) if prob(x) <= observed * (1 + 1e-9)))


def _newcombe(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float]:
    """Newcombe's hybrid score interval of p1 - p2."""
    p1, p2 = k1 / n1, k2 / n2
    l1, u1 = _wilson(k1, n1)
    l2, u2 = _wilson(k2, n2)
    d = p1 - p2
    return (d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2), d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2))


def _standard_oracle(runs: Path, kind: str | None, judge: str) -> dict[str, Any] | None:
    """``standard``'s ground-truth run with ``judge``, degraded by ``kind`` (None: as recorded)."""
    return _load(runs, "standard", f"oracle-{judge}" if kind is None else f"oracle-{kind}-{judge}")


def _joint_table(runs: Path, judges: list[str], kinds: list[str | None]) -> None:
    """The mean error per joint [rad] of each judge on ``standard``'s ground truth, degraded or not."""
    print("\n| judge | video | q1 | q2 | q3 | q4 | q5 | q6 | q7 (wrist) | q1-6 mean |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for judge in judges:
        for kind in kinds:
            cases = (_standard_oracle(runs, kind, judge) or {}).get("cases", [])
            rows = [c["demo_joint_err_rad"] for c in cases if c.get("demo_joint_err_rad")]
            if not rows:
                continue
            mean = [sum(r[j] for r in rows) / len(rows) for j in range(7)]
            cells = " | ".join(f"{m:.4f}" for m in mean)
            video = kind or "ground truth"
            print(f"| {judge} | {video} | {cells} | {sum(mean[:6]) / 6:.4f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--judges", nargs="*", default=["rgbd", "rgb"])
    parser.add_argument("--gap", nargs="*", default=["ours", "first-frame"])
    parser.add_argument("--degrades", nargs="*", default=["autoencoder", "blur", "noise", "hold"])
    args = parser.parse_args()
    if not any(args.runs.glob("*/*.json")) and not any(args.runs.glob("*/*/results.json")):
        parser.error(f"{args.runs} holds no <suite>/<method>-<judge> results (d2a-bench evaluate --out)")

    print(
        "| suite | video | "
        + " | ".join(f"{j} judge: success (95 % CI); failures" for j in args.judges)
        + " |"
    )
    print("|---|---|" + "---|" * len(args.judges))
    for suite in SUITES:
        for method in METHODS:
            docs = [_load(args.runs, suite, f"{method}-{j}") for j in args.judges]
            if all(d is None for d in docs):
                continue
            print(f"| `{suite}` | {method} | " + " | ".join(_cell(d) for d in docs) + " |")

    if args.degrades:
        judges = " | ".join(f"{j} judge" for j in args.judges)
        print(f"\n| `standard`, ground truth degraded | {judges} |")
        print("|---|" + "---|" * len(args.judges))
        for kind in args.degrades:
            docs = [_standard_oracle(args.runs, kind, j) for j in args.judges]
            print(f"| {kind} | " + " | ".join(_cell(d) for d in docs) + " |")
    _joint_table(args.runs, args.judges, [None, *args.degrades])

    gap_header = "against `standard`: difference (95 % CI); Fisher p"
    print(f"\n| method (judge) | suite | success (95 % CI) | {gap_header} |")
    print("|---|---|---|---|")
    for name in args.gap:
        judge = args.judges[0]
        base = _load(args.runs, "standard", f"{name}-{judge}")
        for suite in SUITES:
            doc = _load(args.runs, suite, f"{name}-{judge}")
            if doc is None:
                continue
            n, k = doc["n_cases"], round(doc["success_rate"] * doc["n_cases"])
            lo, hi = _wilson(k, n)
            versus = "reference"
            if base is not None and suite != "standard":
                nb, kb = base["n_cases"], round(base["success_rate"] * base["n_cases"])
                dlo, dhi = _newcombe(k, n, kb, nb)
                versus = (
                    f"{100 * (k / n - kb / nb):+.0f} points ({100 * dlo:+.1f} to {100 * dhi:+.1f}); "
                    f"p = {_fisher_p(k, n, kb, nb):.2g}"
                )
            print(f"| {name} ({judge}) | `{suite}` | {k}/{n} ({100 * lo:.1f}-{100 * hi:.1f}) | {versus} |")


if __name__ == "__main__":
    main()

"""The cases command: ``export-cases``, benchmark inputs for any video model."""

from __future__ import annotations

import argparse
from pathlib import Path

from d2a_bench.cli.common import Subcommands, add_case_arguments, cases_from, positive_int


def run_export_cases(args: argparse.Namespace) -> int:
    from d2a_bench.cases.export import export_cases

    env_id, episodes, seed = cases_from(args)
    out = Path(args.out)
    index = export_cases(env_id, episodes, seed, out, args.format, suite=args.suite, workers=args.workers)
    formats = ", ".join(index["formats"]) or "d2a only"
    print(
        f"{out}: {index['n_cases']} cases of {env_id} (seeds {seed}..{seed + episodes - 1}; formats: "
        f"{formats}); layout in {out / 'FORMAT.md'}"
    )
    return 0


def add_export_cases(sub: Subcommands) -> None:
    """Adds ``d2a-bench export-cases`` and its arguments."""
    p = sub.add_parser("export-cases", help="write benchmark cases for any video model")
    add_case_arguments(p)
    p.add_argument("--out", required=True, help="output folder (created; a re-run resumes it)")
    p.add_argument(
        "--format",
        action="append",
        help="also write a baseline's inputs: tora, draganything, motionctrl, "
        "levitor, or all (repeatable or comma-separated)",
    )
    p.add_argument("--workers", type=positive_int, default=1, help="worker processes (default 1)")
    p.set_defaults(run=run_export_cases)

"""The reports command: ``report``, evaluation runs merged into one table or the paper's Table 1."""

from __future__ import annotations

import argparse
from pathlib import Path

from d2a_bench.cli.common import Subcommands


def run_report(args: argparse.Namespace) -> int:
    from d2a_bench.evaluation.paper_table import paper_tables
    from d2a_bench.evaluation.report import merge_report

    folders = [Path(d) for d in args.dirs]
    out = Path(args.out) if args.out else None
    if args.table:
        print(paper_tables(folders, out, reference=Path(args.reference) if args.reference else None))
        return 0
    print(merge_report(folders, out))
    return 0


def add_report(sub: Subcommands) -> None:
    """Adds ``d2a-bench report`` and its arguments."""
    p = sub.add_parser("report", help="merge evaluation runs into one table, plot and paired comparison")
    p.add_argument(
        "dirs", nargs="+", help="results folders of d2a-bench evaluate, or their results.json files"
    )
    p.add_argument(
        "--out", help="write report.md, report.png and report.json here (with --table: table.md, table.tex)"
    )
    p.add_argument(
        "--table",
        action="store_true",
        help="print the runs as the paper's Table 1 (Markdown, then LaTeX), each row paired with --reference",
    )
    p.add_argument(
        "--reference", help="with --table: the run the rows are paired with (default: the first ours run)"
    )
    p.set_defaults(run=run_report)

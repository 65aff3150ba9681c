"""The ``d2a-bench`` command line: one module per command group, each only parsing arguments,
calling library code and printing (``data``, ``cases``, ``training``, ``evaluation``, ``reports``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from d2a_bench.cli.cases import add_export_cases
from d2a_bench.cli.data import add_envs, add_export_dataset, add_generate, add_preview, add_validate
from d2a_bench.cli.evaluation import add_check, add_evaluate
from d2a_bench.cli.reports import add_report
from d2a_bench.cli.training import add_train_generator, add_train_policy
from d2a_bench.errors import D2AError

DESCRIPTION = (
    "d2a-bench: a simulation benchmark for trajectory-conditioned robot video generation "
    "(the Draw2Act protocol). Record demonstrations, export benchmark cases, score a video "
    "model by the joints a policy reads from its videos, replayed in MuJoCo. "
    "'d2a-bench COMMAND --help' describes each command."
)

COMMANDS = (
    add_generate,
    add_validate,
    add_preview,
    add_export_cases,
    add_export_dataset,
    add_train_policy,
    add_train_generator,
    add_evaluate,
    add_report,
    add_check,
    add_envs,
)
"""Every command's parser, in the order ``d2a-bench --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="d2a-bench", description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    # Killed with kill -9, this process leaves its worker pool's semaphores to
    # multiprocessing's resource tracker, which removes them and warns about each
    # run; the tracker takes its warning filters from here when it starts.
    quiet = "ignore:resource_tracker:UserWarning"
    if quiet not in sys.warnoptions:
        sys.warnoptions.append(quiet)
    args = build_parser().parse_args(argv)
    from d2a_bench.allocator import keep_freed_memory

    keep_freed_memory()  # big tensors reuse freed memory instead of page-faulting fresh maps
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except D2AError as exc:
        print(f"d2a-bench {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"d2a-bench {args.command}: interrupted; re-run the same command to resume",
            file=sys.stderr,
        )
        return 130

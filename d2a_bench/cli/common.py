"""What several commands share: argument types that refuse bad counts, the case and executor
arguments, and ``--method-option`` parsing."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from d2a_bench.errors import InvalidArgumentError

Subcommands = argparse._SubParsersAction  # argparse names no public type for it


def _whole_number(text: str, minimum: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be {what}, got {value}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: a whole number of at least 1 (steps, batches, threads, workers)."""
    return _whole_number(text, 1, "at least 1")


def non_negative_int(text: str) -> int:
    """An argparse type: a whole number of at least 0 (0: none)."""
    return _whole_number(text, 0, "0 or more")


def int_list(text: str) -> tuple[int, ...]:
    """An argparse type: comma-separated positive whole numbers (``--widths 32,64,128``)."""
    try:
        values = tuple(int(w) for w in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated whole numbers, got {text!r}") from None
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"every value must be at least 1, got {text!r}")
    return values


def method_options(pairs: list[str] | None) -> dict[str, str]:
    """``--method-option KEY=VALUE`` pairs as keyword arguments (``-`` in a key read as ``_``)."""
    options = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InvalidArgumentError(f"--method-option takes KEY=VALUE, got {pair!r}")
        options[key.replace("-", "_")] = value
    return options


def cases_from(args: argparse.Namespace) -> tuple[str, int, int]:
    """(env id, episodes, seed) from --suite or --episodes/--seed/--env."""
    from d2a_bench.registration import DEFAULT_ENV_ID

    env_id, episodes, seed = cases_asked(args)
    if episodes is None:
        raise InvalidArgumentError("give --suite NAME or --episodes N [--seed S]")
    return env_id or DEFAULT_ENV_ID, episodes, seed or 0


def cases_asked(args: argparse.Namespace) -> tuple[str | None, int | None, int | None]:
    """(env id, episodes, seed) as --suite or --episodes/--seed/--env give them; None where not given."""
    from d2a_bench.suites import get_suite

    if args.suite:
        if args.episodes is not None or args.seed is not None:
            raise InvalidArgumentError("give either --suite or --episodes/--seed, not both")
        suite = get_suite(args.suite, args.benchmarks)
        return suite.env_id, suite.episodes, suite.seed
    if args.episodes is None and args.seed is not None:
        raise InvalidArgumentError("--seed needs --episodes N")
    return args.env, args.episodes, args.seed


def executor_factory(args: argparse.Namespace) -> Callable[[], Any]:
    """Makes the executor when the command has checked its other arguments."""
    from d2a_bench.executors import make_executor

    def factory() -> Any:
        return make_executor(
            args.executor, args.workers, address=args.address, connect_timeout_s=args.connect_timeout
        )

    return factory


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """Where the work runs: ``--executor local|ray`` and its settings (see ``d2a_bench.executors``)."""
    from d2a_bench.executors import EXECUTORS
    from d2a_bench.executors.ray_cluster import MAX_DEFAULT_SHARD

    p.add_argument(
        "--workers",
        type=positive_int,
        help="local: worker processes (default 1); ray: shards in flight (default: as many as the "
        "cluster's CPUs allow; without --address also the CPUs of the Ray instance started here)",
    )
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local: spawned processes on this machine (default); ray: Ray tasks, needs d2a-bench[ray]",
    )
    p.add_argument(
        "--address",
        help="with --executor ray: a Ray head's HOST:PORT, ray://HOST:PORT or auto "
        "(default: start a Ray instance on this machine); --out must be on a filesystem every node sees",
    )
    p.add_argument(
        "--shard-size",
        type=positive_int,
        help="episodes a task: what a lost worker costs and a re-run redoes "
        f"(default: 1 local; on ray about 8 shards a worker, at most {MAX_DEFAULT_SHARD})",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        help="seconds a Ray head may take to answer (default 15)",
    )


def add_device_argument(p: argparse.ArgumentParser, command: str) -> None:
    p.add_argument(
        "--device",
        choices=("auto", "cpu", "cuda"),
        default="auto",
        help="auto: this process's GPU when torch sees one, else the CPU. Several processes: launch with "
        f"torchrun --nproc-per-node N -m d2a_bench {command} ... (data parallel; gloo on CPUs)",
    )


def add_case_arguments(p: argparse.ArgumentParser) -> None:
    """Which cases a command runs: ``--suite`` or ``--episodes/--seed/--env`` (see ``cases_from``)."""
    p.add_argument("--suite", help="a suite of benchmarks.yaml (smoke, standard, ...)")
    p.add_argument("--benchmarks", help="benchmarks file (default: the shipped benchmarks.yaml)")
    p.add_argument("--env", help="env id, with --episodes (default D2A-PickPlace-v0)")
    p.add_argument("--episodes", type=int, help="number of cases N, instead of --suite")
    p.add_argument("--seed", type=int, help="case i replays seed S + i (default 0)")
